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
pub(crate) struct Stage<'a> {
    pub target: &'a Prepared,
    pub source: &'a Prepared,
    pub init: Iso3,
    pub max_dist_m: f64,
    pub voxel_m: f64,
    pub tolerance: f64,
    pub params: &'a CellscanParams,
    /// The finest level: its own residual and kernel, and `excluded` applies.
    pub finest: bool,
    /// Target points left out (the border), by index.
    pub excluded: Option<&'a [bool]>,
}

impl Stage<'_> {
    /// Runs the stage with the residual its level calls for.
    pub fn run(&self) -> RegistrationResult {
        let residual = if self.finest {
            self.params.fine_residual
        } else {
            FineResidual::Symmetric
        };
        // One monomorphised solve per residual type.
        match residual {
            FineResidual::PointToPlane => self.with(crate::PointToPlane),
            FineResidual::FrozenSymmetric => self.with(crate::FrozenSymmetric::default()),
            FineResidual::Gicp => self.with(crate::Gicp::default()),
            FineResidual::Symmetric => self.with(SymmetricPointToPlane),
        }
    }

    /// `residual` under the annealed kernel, or plain least squares on the finest level when
    /// `fine_kernel_kappa` is unset.
    fn with<F: Factor>(&self, residual: F) -> RegistrationResult {
        let kappa = match (self.finest, self.params.fine_kernel_kappa) {
            (true, None) => return self.solve(residual),
            (true, Some(k)) => k,
            (false, _) => self.params.kernel_kappa,
        };
        self.solve(Annealed {
            factor: residual,
            kernel: GemanMcClure { c: self.max_dist_m },
            kappa,
            floor_m: self.params.kernel_floor * self.voxel_m,
        })
    }

    /// One LM run of `factor` on the prepared clouds within `max_dist_m`.
    fn solve<F: Factor>(&self, factor: F) -> RegistrationResult {
        let clouds = Clouds::new(&self.target.cloud, &self.source.cloud);
        let correspondences = CorrespondenceParams {
            max_dist_m: self.max_dist_m,
            ..CorrespondenceParams::default()
        };
        let mut problem = IcpProblem::new(
            clouds,
            &self.target.index,
            None::<&KdTree>,
            factor,
            correspondences,
        );
        problem.excluded_targets = self.excluded;
        let l = crate::Problem::length_scale_m(&problem).max(self.voxel_m);
        let stop = DeltaCriteria {
            rotation_eps_rad: self.tolerance * self.voxel_m / l,
            translation_eps_m: self.tolerance * self.voxel_m,
            relative_error_eps: 0.0,
            max_iterations: self.params.max_iterations,
        };
        let mut r = LevenbergMarquardt {
            anderson_depth: self.params.anderson_depth,
            ..LevenbergMarquardt::default()
        }
        .solve(&mut problem, self.init, &stop);
        // Source points matched to the target's border do overlap it: they count in the fitness.
        let n = self.source.cloud.len().max(1) as f64;
        r.fitness = f64::from(r.inliers + problem.dropped()) / n;
        r
    }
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
