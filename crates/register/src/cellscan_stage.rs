//! One stage of cellscan ICP: the residual of its level under the annealed kernel (or least squares on
//! the finest level), solved by Levenberg-Marquardt within the stage's bound.

use crate::annealed::Annealed;
use crate::cellscan_icp::{CellscanParams, FineResidual, NEEDS};
use crate::clouds::{COVARIANCES, Clouds, Needs};
use crate::correspondence::CorrespondenceParams;
use crate::multi_scale::Prepared;
use crate::problem::IcpProblem;
use crate::{
    DeltaCriteria, Factor, GemanMcClure, LevenbergMarquardt, RegistrationResult, Solver,
    SymmetricPointToPlane,
};
use cellscan_cloud::KdTree;
use cellscan_geom::Iso3;

/// One stage of cellscan ICP on prepared clouds (normals on both), bound `max_dist_m`, voxel `voxel_m`.
pub(crate) fn stage(
    target: &Prepared,
    source: &Prepared,
    init: Iso3,
    max_dist_m: f64,
    voxel_m: f64,
    tolerance: f64,
    params: &CellscanParams,
    finest: bool,
    excluded: Option<&[bool]>,
) -> RegistrationResult {
    let residual = if finest {
        params.fine_residual
    } else {
        FineResidual::Symmetric
    };
    if residual == FineResidual::PointToPlane {
        stage_with(
            target,
            source,
            init,
            max_dist_m,
            voxel_m,
            tolerance,
            params,
            finest,
            excluded,
            crate::PointToPlane,
        )
    } else if residual == FineResidual::FrozenSymmetric {
        stage_with(
            target,
            source,
            init,
            max_dist_m,
            voxel_m,
            tolerance,
            params,
            finest,
            excluded,
            crate::FrozenSymmetric::default(),
        )
    } else if residual == FineResidual::Gicp {
        stage_with(
            target,
            source,
            init,
            max_dist_m,
            voxel_m,
            tolerance,
            params,
            finest,
            excluded,
            crate::Gicp::default(),
        )
    } else {
        stage_with(
            target,
            source,
            init,
            max_dist_m,
            voxel_m,
            tolerance,
            params,
            finest,
            excluded,
            SymmetricPointToPlane,
        )
    }
}

fn stage_with<F: Factor>(
    target: &Prepared,
    source: &Prepared,
    init: Iso3,
    max_dist_m: f64,
    voxel_m: f64,
    tolerance: f64,
    params: &CellscanParams,
    finest: bool,
    excluded: Option<&[bool]>,
    residual: F,
) -> RegistrationResult {
    let (kappa, c0) = match (finest, params.fine_kernel_kappa) {
        (true, None) => {
            return solve_stage(
                target, source, init, max_dist_m, voxel_m, tolerance, params, residual, excluded,
            );
        }
        (true, Some(k)) => (k, max_dist_m),
        (false, _) => (params.kernel_kappa, max_dist_m),
    };
    let factor = Annealed {
        factor: residual,
        kernel: GemanMcClure { c: c0 },
        kappa,
        floor_m: params.kernel_floor * voxel_m,
    };
    solve_stage(
        target, source, init, max_dist_m, voxel_m, tolerance, params, factor, excluded,
    )
}

/// One LM run of `factor` on the prepared clouds within `max_dist_m`.
fn solve_stage<F: Factor>(
    target: &Prepared,
    source: &Prepared,
    init: Iso3,
    max_dist_m: f64,
    voxel_m: f64,
    tolerance: f64,
    params: &CellscanParams,
    factor: F,
    excluded: Option<&[bool]>,
) -> RegistrationResult {
    let clouds = Clouds::new(&target.cloud, &source.cloud);
    let correspondences = CorrespondenceParams {
        max_dist_m,
        ..CorrespondenceParams::default()
    };
    let mut problem = IcpProblem::new(
        clouds,
        &target.index,
        None::<&KdTree>,
        factor,
        correspondences,
    );
    problem.excluded_targets = excluded;
    let l = crate::Problem::length_scale_m(&problem).max(voxel_m);
    let stop = DeltaCriteria {
        rotation_eps_rad: tolerance * voxel_m / l,
        translation_eps_m: tolerance * voxel_m,
        relative_error_eps: 0.0,
        max_iterations: params.max_iterations,
    };
    let mut r = LevenbergMarquardt::default().solve(&mut problem, init, &stop);
    // Source points matched to the target's border do overlap it: they count in the fitness.
    let n = source.cloud.len().max(1) as f64;
    r.fitness = f64::from(r.inliers + problem.dropped()) / n;
    r
}

/// The attributes the finest level needs for `residual` (normals, plus covariances for GICP).
pub(crate) fn fine_needs(residual: FineResidual) -> Needs {
    if residual == FineResidual::Gicp {
        NEEDS.union(Needs {
            target: COVARIANCES,
            source: COVARIANCES,
        })
    } else {
        NEEDS
    }
}
