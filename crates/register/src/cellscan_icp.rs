//! cellscan ICP, the default method; its equations and the measured comparison are in the docs of
//! [`CellscanParams`] (`cellscan_icp.md`).

use crate::cellscan_fine::{finest_clouds, target_border};
use crate::cellscan_stage::{Stage, fine_needs};
use crate::clouds::{NORMALS, Needs};
use crate::correspondence::quantile;
use crate::multi_scale::{Level, PrepareParams, Prepared, Pyramid, PyramidParams};
use crate::validate::check_inputs;
use crate::{Error, RegistrationResult, StopReason};
use cellscan_cloud::{KdTree, PointCloud, SpatialIndex};
use cellscan_geom::{Iso3, Point3, pose_difference};

/// The attributes cellscan ICP reads from prepared clouds (it estimates them itself in [`align_cellscan`]).
pub(crate) const NEEDS: Needs = Needs {
    target: NORMALS,
    source: NORMALS,
};

/// Parameters of cellscan ICP. Lengths in metres.
///
#[doc = include_str!("cellscan_icp.md")]
#[derive(Debug, Clone, PartialEq)]
pub struct CellscanParams {
    /// Finest voxel `v`. Default `None`: the median nearest-neighbour spacing of the target (sampled).
    pub voxel_m: Option<f64>,
    /// Number of pyramid levels `L`. Default 3.
    pub levels: usize,
    /// Voxel ratio `f` between consecutive levels. Default 3.
    pub level_ratio: f64,
    /// Correspondence bound of the coarsest stage. Default `None`: 5 times the coarsest voxel or the
    /// source's RMS radius, whichever is larger (the annealed kernel, not the bound, rejects outliers there).
    pub max_dist_m: Option<f64>,
    /// Finer stages bound correspondences at this many voxels. Default 3.
    pub dist_factor: f64,
    /// κ: kernel scale = κ × the residuals' MAD (scaled to σ). Default 3.
    pub kernel_kappa: f64,
    /// κ of the finest stage (its kernel starts at the finest bound). Default `Some(3)`; `None`:
    /// least squares within the finest bound ([`CellscanParams::low_noise`]).
    pub fine_kernel_kappa: Option<f64>,
    /// γ: the kernel scale never goes below γ × the stage voxel. Default 0.5.
    pub kernel_floor: f64,
    /// Coarse levels with fewer points than this (in either cloud) are skipped. Default 200.
    pub min_level_points: usize,
    /// Iteration cap per stage. Default 30.
    pub max_iterations: u32,
    /// Step tolerance of the coarse stages, in voxels. Default 1e-2.
    pub coarse_tolerance: f64,
    /// Step tolerance of the finest stage, in voxels. Default 1e-3.
    pub fine_tolerance: f64,
    /// Denoising of the finest stage: when both clouds' noise across the surface (estimated from the
    /// moves of step 4a) exceeds this many finest voxels, both are projected onto their local planes.
    /// Default `Some(0.1)`; `None`: never (nor step 4b).
    pub denoise_min_noise: Option<f64>,
    /// ... and when on both the moves are noise, not curvature: [`crate::Denoised::growth`] below this. Default 2.0
    /// (1.5 refused dense 848x480 views, whose noise of 0.6-0.7 finest voxels alone gives 1.57-1.69, and
    /// left their k = 20 normals ~20° off: 8 views at 2 mm, seeds 11/12, 0.136/1.23 and 0.091/1.18 deg/mm
    /// against 0.065/0.35 and 0.067/0.59; 212x120 views, 1.24-1.34, unchanged).
    pub denoise_max_growth: f64,
    /// A scan against a model (step 4b of `cellscan_icp.md`): when the target is noise-free (its
    /// noise at most [`CellscanParams::denoise_min_noise`] voxels) and the source noisy, the finest
    /// stage runs on the source projected onto the planes fitted to this many of its nearest
    /// neighbours (normals from the same fits). Default `Some(40)`; `None`: the level's source.
    pub model_knn: Option<usize>,
    /// How normals are estimated at each level.
    pub prepare: PrepareParams,
    /// The residual of the finest level. Default [`FineResidual::Symmetric`].
    pub fine_residual: FineResidual,
    /// The finest stage drops the pairs whose target point is on the target's border: its
    /// one-sidedness ([`Denoised::one_sided`], step 3a of `cellscan_icp.md`) above this. Default
    /// `Some(0.3)`; `None` keeps them ([`CellscanParams::low_noise`]).
    pub border_ratio: Option<f64>,
    /// Anderson acceleration of every stage over this many past steps (step 5a of `cellscan_icp.md`);
    /// 0: none. Default 5.
    pub anderson_depth: usize,
}

/// The residual of cellscan ICP's finest level (the coarse levels always use symmetric point-to-plane).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum FineResidual {
    /// Symmetric point-to-plane, differentiated exactly (the source normal turns with the step).
    #[default]
    Symmetric,
    /// Symmetric point-to-plane with the source normals frozen per iteration ([`crate::FrozenSymmetric`]).
    FrozenSymmetric,
    /// Point-to-plane on the target normals.
    PointToPlane,
    /// Generalized ICP (needs covariances on both clouds).
    Gicp,
}

impl Default for CellscanParams {
    fn default() -> Self {
        Self {
            voxel_m: None,
            levels: 3,
            level_ratio: 3.0,
            max_dist_m: None,
            dist_factor: 3.0,
            kernel_kappa: 3.0,
            fine_kernel_kappa: Some(3.0),
            denoise_min_noise: Some(0.1),
            denoise_max_growth: 2.0,
            model_knn: Some(40),
            kernel_floor: 0.5,
            min_level_points: 200,
            max_iterations: 30,
            coarse_tolerance: 1e-2,
            fine_tolerance: 1e-3,
            prepare: PrepareParams {
                denoise_finest: true,
                ..PrepareParams::default()
            },
            fine_residual: FineResidual::Symmetric,
            border_ratio: Some(0.3),
            anderson_depth: 5,
        }
    }
}

impl CellscanParams {
    /// The low-noise finest stage of the measured table (`cellscan_icp.md`): normals from 40
    /// neighbours, frozen source normals, least squares within the finest bound, both clouds
    /// denoised when both are noisy, no border test. It wins the panel pairs at seed 0 but is not the
    /// default: on the 8-view reconstruction test of cellscan-recon (212 × 120 views) its worst
    /// relative pose is 0.288° / 1.35 mm against the default's 0.099° / 0.52 mm.
    pub fn low_noise() -> Self {
        Self {
            fine_kernel_kappa: None,
            border_ratio: None,
            fine_residual: FineResidual::FrozenSymmetric,
            prepare: PrepareParams {
                finest_knn: Some(40),
                ..Self::default().prepare
            },
            ..Self::default()
        }
    }

    /// The voxels of the pyramid, coarse to fine, for the finest voxel `v`.
    pub fn voxels_m(&self, v: f64) -> Vec<f64> {
        let levels = self.levels.max(1);
        (0..levels)
            .map(|l| v * self.level_ratio.powi((levels - 1 - l) as i32))
            .collect()
    }
}

/// Runs the stages over prepared pyramids (same number of levels, coarse first, normals on every level;
/// covariances too on the finest for [`FineResidual::Gicp`]).
///
/// With `params.max_dist_m` unset the coarsest bound is the wide `max(5 v_0, R)`; when that run ends
/// farther from the start than the local bound `5 v_0` could have moved it, the schedule is run again
/// with the local bound and the result with the higher fitness at the finest bound is kept (lower
/// RMSE on a tie): a wide bound reaches far starts, but on partly overlapping views it can also drag a
/// good start away (the guard of step 6). When the coarsest stage alone moved the source that far and
/// left less of it near the target than the start had, the wide run ends there and only the local
/// one runs.
///
/// # Errors
/// [`Error::InvalidParameter`] for pyramids of different depths or empty ones,
/// [`Error::MissingAttribute`] when a level lacks an attribute it needs.
pub fn align_cellscan_pyramids(
    target: &Pyramid,
    source: &Pyramid,
    init_target_from_source: Iso3,
    params: &CellscanParams,
) -> Result<RegistrationResult, Error> {
    let n = target.levels.len();
    if n == 0 || n != source.levels.len() {
        return Err(Error::InvalidParameter {
            name: "levels",
            reason: format!("target has {n} levels, source {}", source.levels.len()),
        });
    }
    for (l, (tl, sl)) in target.levels.iter().zip(&source.levels).enumerate() {
        let needs = if l + 1 == n {
            fine_needs(params.fine_residual)
        } else {
            NEEDS
        };
        needs.check(&tl.prepared.cloud, &sl.prepared.cloud)?;
    }
    let (t0, s0) = (&target.levels[0], &source.levels[0]);
    let v0 = t0.voxel_m.max(s0.voxel_m).max(1e-9);
    let local = local_bound_m(v0);
    let bound = params
        .max_dist_m
        .unwrap_or_else(|| local.max(centroid_and_rms_radius(&s0.prepared.cloud).1));
    let fine_clouds = finest_clouds(target, source, params)?;
    let fine = fine_clouds.pair(target);
    let border = target_border(target, params);
    let fine = Fine {
        clouds: fine,
        excluded: border.as_deref(),
    };
    let wide_bound = params.max_dist_m.is_none() && bound > local;
    let coarse = run_levels(
        target,
        source,
        &fine,
        0..1,
        init_target_from_source,
        bound,
        params,
    )?;
    let spread = Spread::of(&s0.prepared.cloud);
    let local_run = || {
        run_levels(
            target,
            source,
            &fine,
            0..n,
            init_target_from_source,
            local,
            params,
        )
    };
    if wide_bound
        && n > 1
        && spread.moved(&init_target_from_source, &coarse.target_from_source) > local
        && within_fraction(t0, s0, &coarse.target_from_source, local)
            < within_fraction(t0, s0, &init_target_from_source, local)
    {
        // The wide bound dragged the source away from overlap: the rest of the wide run would
        // only refine a wrong pose (measured on the `multiview` bench: a quarter of its pairs,
        // fitness 0.01-0.3 against 0.5-0.7 from the local run).
        let mut near = local_run()?;
        near.iterations += coarse.iterations;
        return Ok(near);
    }
    let wide = if n > 1 && !ends_schedule(coarse.stop) {
        let mut rest = run_levels(
            target,
            source,
            &fine,
            1..n,
            coarse.target_from_source,
            bound,
            params,
        )?;
        rest.iterations += coarse.iterations;
        rest
    } else {
        coarse
    };
    if !wide_bound || spread.moved(&init_target_from_source, &wide.target_from_source) <= local {
        return Ok(wide);
    }
    let mut near = local_run()?;
    near.iterations += wide.iterations;
    let better =
        near.fitness > wide.fitness || (near.fitness == wide.fitness && near.rmse_m < wide.rmse_m);
    Ok(if better {
        near
    } else {
        RegistrationResult {
            iterations: near.iterations,
            ..wide
        }
    })
}

/// What the finest stage runs on: the projected clouds (target, source) instead of the level's, and
/// the target points it may not match.
struct Fine<'a> {
    clouds: Option<(&'a Prepared, &'a Prepared)>,
    excluded: Option<&'a [bool]>,
}

/// The stages of `levels` (coarse to fine) from `init`, the coarsest level of the pyramids bounded
/// at `first_bound_m` and each finer one at the smaller of that and `dist_factor` voxels; `fine`
/// replaces the finest level's clouds (target, source). Its iteration count is of these levels.
fn run_levels(
    target: &Pyramid,
    source: &Pyramid,
    fine: &Fine<'_>,
    levels: std::ops::Range<usize>,
    init: Iso3,
    first_bound_m: f64,
    params: &CellscanParams,
) -> Result<RegistrationResult, Error> {
    let n = target.levels.len();
    let mut t = init;
    let mut iterations = 0;
    let mut last = None;
    for l in levels {
        let (Some(tl), Some(sl)) = (target.levels.get(l), source.levels.get(l)) else {
            break;
        };
        let v = tl.voxel_m.max(sl.voxel_m).max(1e-9);
        let dist = target.levels[..=l]
            .iter()
            .zip(&source.levels[..=l])
            .skip(1)
            .map(|(a, b)| params.dist_factor * a.voxel_m.max(b.voxel_m).max(1e-9))
            .fold(first_bound_m, f64::min);
        let tol = if l + 1 == n {
            params.fine_tolerance
        } else {
            params.coarse_tolerance
        };
        let finest = l + 1 == n;
        let (tc, sc) = match fine.clouds {
            Some(f) if finest => f,
            _ => (&tl.prepared, &sl.prepared),
        };
        let excluded = fine.excluded.filter(|_| finest);
        let mut r = Stage {
            target: tc,
            source: sc,
            init: t,
            max_dist_m: dist,
            voxel_m: v,
            tolerance: tol,
            params,
            finest,
            excluded,
        }
        .run();
        iterations += r.iterations;
        r.iterations = iterations;
        t = r.target_from_source;
        let stop = r.stop;
        last = Some(r);
        if ends_schedule(stop) {
            break;
        }
    }
    last.ok_or(Error::InvalidParameter {
        name: "levels",
        reason: "no levels".into(),
    })
}

/// One stage of cellscan ICP on prepared clouds (normals on both), bound `max_dist_m` (see [`crate::align_prepared`]).
pub(crate) fn align_cellscan_prepared(
    target: &Prepared,
    source: &Prepared,
    init: Iso3,
    max_dist_m: f64,
    params: &CellscanParams,
) -> Result<RegistrationResult, Error> {
    fine_needs(params.fine_residual).check(&target.cloud, &source.cloud)?;
    let v = params
        .voxel_m
        .unwrap_or(max_dist_m / params.dist_factor.max(1.0));
    Ok(Stage {
        target,
        source,
        init,
        max_dist_m,
        voxel_m: v,
        tolerance: params.fine_tolerance,
        params,
        finest: true,
        excluded: None,
    }
    .run())
}

/// cellscan ICP's local bound for pyramids whose coarsest voxel is `coarsest_voxel_m`: 5 voxels,
/// what a start with an error of a few voxels needs (the guard of step 6; the wide bound is the
/// source's RMS radius).
pub fn local_bound_m(coarsest_voxel_m: f64) -> f64 {
    5.0 * coarsest_voxel_m
}

/// Whether a stage's stop ends the schedule (the finer levels would not start from a pose).
fn ends_schedule(stop: StopReason) -> bool {
    matches!(
        stop,
        StopReason::TooFewCorrespondences | StopReason::Diverged
    )
}

/// The fraction of a sample of `source`'s points (about 2000) that have a point of `target`
/// within `dist_m` at `target_from_source`.
fn within_fraction(target: &Level, source: &Level, target_from_source: &Iso3, dist_m: f64) -> f64 {
    let points = &source.prepared.cloud.positions;
    let stride = points.len().div_ceil(2000).max(1);
    let (mut tried, mut near) = (0usize, 0usize);
    for p in points.iter().step_by(stride) {
        let q = (target_from_source * p.cast::<f64>()).cast::<f32>();
        tried += 1;
        near += usize::from(
            target
                .prepared
                .index
                .nearest_within(&q, dist_m as f32)
                .is_some(),
        );
    }
    near as f64 / tried.max(1) as f64
}

/// Where a cloud's points are, for telling how far a pose change moves them.
#[derive(Debug, Clone, Copy)]
struct Spread {
    centroid: Point3,
    rms_radius_m: f64,
}

impl Spread {
    fn of(cloud: &PointCloud) -> Self {
        let (c, r) = centroid_and_rms_radius(cloud);
        Self {
            centroid: Point3::from(c),
            rms_radius_m: r,
        }
    }

    /// How far going from `from` to `to` moves the points: the centroid's move, and the rotation
    /// times the RMS radius. (Not the move of the frame's origin: a view's frame is its camera, a
    /// third of a metre from its points, where a rotation of a degree alone moves the origin 6 mm.)
    fn moved(&self, from: &Iso3, to: &Iso3) -> f64 {
        let d = pose_difference(from, to);
        (to * self.centroid - from * self.centroid).norm() + d.rotation_rad * self.rms_radius_m
    }
}

/// A cloud's centroid and the RMS distance of its points from it, metres.
fn centroid_and_rms_radius(cloud: &PointCloud) -> (cellscan_geom::Vec3, f64) {
    let n = cloud.len().max(1) as f64;
    let c = cloud
        .positions
        .iter()
        .map(|p| p.coords.cast::<f64>())
        .sum::<cellscan_geom::Vec3>()
        / n;
    let r = (cloud
        .positions
        .iter()
        .map(|p| (p.coords.cast::<f64>() - c).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    (c, r)
}

/// The median distance from a sample of points to their nearest other point, metres.
pub fn median_spacing_m(cloud: &PointCloud, index: &impl SpatialIndex) -> Option<f64> {
    let stride = cloud.len().div_ceil(2000).max(1);
    let mut out = Vec::new();
    let d: Vec<f64> = cloud
        .positions
        .iter()
        .step_by(stride)
        .filter_map(|p| {
            index.knn_within(p, 2, f32::INFINITY, &mut out);
            out.get(1).map(|n| f64::from(n.dist_sq).sqrt())
        })
        .filter(|d| *d > 0.0)
        .collect();
    (!d.is_empty()).then(|| quantile(d, 0.5))
}

/// cellscan ICP from raw clouds: builds both pyramids (normals at each level), then runs the stages.
///
/// The finest voxel is `params.voxel_m`, or the target's median point spacing.
///
/// # Errors
/// Fewer than 3 points, all points identical, a non-rigid init, or a level that cannot be prepared.
pub fn align_cellscan(
    target: &PointCloud,
    source: &PointCloud,
    init_target_from_source: Iso3,
    params: &CellscanParams,
) -> Result<RegistrationResult, Error> {
    check_inputs(target, source, &init_target_from_source, &Needs::default())?;
    let v = match params.voxel_m {
        Some(v) if v.is_finite() && v > 0.0 => v,
        Some(v) => {
            return Err(Error::InvalidParameter {
                name: "voxel_m",
                reason: format!("{v} m"),
            });
        }
        None => {
            let tree = KdTree::build(&target.positions)?;
            median_spacing_m(target, &tree).unwrap_or(1e-3)
        }
    };
    let pyramid = |cloud: &PointCloud| {
        let voxels = params.voxels_m(v);
        Pyramid::build(
            cloud,
            &PyramidParams {
                voxels_m: voxels,
                needs: fine_needs(params.fine_residual).target,
                prepare: params.prepare,
            },
        )
    };
    let (mut tp, mut sp) = (pyramid(target)?, pyramid(source)?);
    // Too coarse a level has too few points to say anything: skip it (the finest is always kept).
    while tp.levels.len() > 1
        && (tp.levels[0].prepared.cloud.len() < params.min_level_points
            || sp.levels[0].prepared.cloud.len() < params.min_level_points)
    {
        tp.levels.remove(0);
        sp.levels.remove(0);
    }
    align_cellscan_pyramids(&tp, &sp, init_target_from_source, params)
}
