//! Pairwise edges: which views overlap at their starting poses, and their registration.
//!
//! Two views overlap when their world-frame bounding boxes (grown by `overlap_dist_m`) intersect and a
//! sample of one view's points lies within `overlap_dist_m` of the other's (the larger of the two
//! fractions is the overlap ratio). Each overlapping pair `(i, j)` is registered with cellscan-register
//! (`target = i`, `source = j`, both in their camera frames, started at `start_i⁻¹ start_j`), which gives
//! the measurement `i_from_j`, its fitness, RMSE and information matrix.
//!
//! The ICP information matrix counts every correspondence as independent, so it is far too confident
//! for a pose graph that also holds the robot's priors. Its shape (which directions are constrained and
//! how much more rotation than translation) is kept, and its scale is set so that the best-constrained
//! translation direction has the standard deviation `edge_sigma_m`.

use crate::Progress;
use cellscan_cloud::Attributes;
use cellscan_cloud::{Aabb, KdTree, PointCloud, SpatialIndex};
use cellscan_geom::{Iso3, Mat3, Mat6};
use cellscan_register::{
    AlignParams, CellscanParams, FineResidual, Method, PrepareParams, Pyramid, PyramidParams,
    align, align_cellscan_pyramids, local_bound_m, median_spacing_m,
};
use rayon::prelude::*;

/// Parameters of the pairwise stage.
#[derive(Debug, Clone, PartialEq)]
pub struct PairParams {
    /// Distance under which points of two views count as overlapping at the starting poses, metres.
    /// It must cover the starting poses' error. Default 0.02.
    pub overlap_dist_m: f64,
    /// Pairs whose overlap ratio is below this are not registered. Default 0.1.
    pub min_overlap: f64,
    /// Edges whose fitness is below this are dropped. Default 0.3.
    pub min_fitness: f64,
    /// Standard deviation given to an edge along its best-constrained translation, metres. Default 0.2 mm.
    pub edge_sigma_m: f64,
    /// Points sampled per view to measure overlaps. Default 2000.
    pub overlap_samples: usize,
    /// [`select_edges`] keeps each view's this many best-overlapping pairs (and what keeps the views
    /// connected); `None` keeps every overlapping pair. Default `Some(8)`: the pairs are noise-limited,
    /// so every pair kept makes the graph more accurate (10-view bench: 0.19° / 0.93 mm with 4, 0.13° /
    /// 0.68 mm with 6, 0.11° / 0.52 mm with 8 or all), while the cap keeps big sets from growing as n².
    pub max_neighbours: Option<usize>,
    /// The registration (cellscan ICP by default; [`crate::ReconParams::default`] adds
    /// [`denoised_cellscan`]).
    pub align: AlignParams,
    /// Whether cellscan ICP's first stage may use its wide bound (the source's RMS radius, which
    /// reaches starts far off) rather than its local bound ([`local_bound_m`], 5 voxels of the
    /// coarsest level used). Default `false`: the starts of a view set come from a robot, a few
    /// degrees and millimetres off at worst, and on partly overlapping views the wide bound drags
    /// the source away from the overlap (on the `multiview` bench, 11 of 44 pairs ended 3-160°
    /// off with fitness 0.01-0.3 until cellscan ICP's guard reran them locally); with the local
    /// bound the bench takes half the iterations (1513 -> 757) for the same poses (0.050° /
    /// 0.28 mm -> 0.048° / 0.28 mm), the 8-view set-up over seeds 11-14 and the eye-to-hand rig
    /// end the same within 0.005°. Set it for view sets whose starts are far off (library only, not
    /// in the view-set file yet). It acts on the pairs registered on the views' pyramids, as all are
    /// unless a view's spacing cannot be measured (then each pair runs cellscan ICP's own schedule).
    pub wide_first_stage: bool,
}

/// `base` with the denoised finest stage (step 4a of `cellscan_icp.md`: each finest-level point
/// moved along its normal onto the plane of its nearest neighbours, on both views, when both views'
/// noise across the surface exceeds 0.1 voxel and is noise, not curvature); all else of `base` kept
/// (with the default: the annealed kernel and the border test).
///
/// Why: a depth camera's noise (D435: σ = 1.2 mm at 0.35 m) is about the views' point spacing, so
/// the nearest target point of a source point is chosen by the noise more than by the position:
/// when the source moves along the normal its matches follow it. Measured on the `multiview`
/// bench's views from the true pose (`examples/pair_truth.rs --probe`): the re-associated restoring
/// force is only 40 % of the Gauss-Newton model's along the normal (60 % "stickiness", 5-10 %
/// without noise), 7-25 % along the directions only the shape constrains, and the pairs end 5-45
/// σ of their information matrix from the truth (1.3-7 σ of the sandwich `K⁻¹ H K⁻¹`). Projected,
/// the clouds keep their information but not the noise that the matches follow (stickiness along
/// the normal 60 % → 10 %): pair error from the truth 0.056° → 0.025° (mean of 10 pairs), the
/// bench's worst relative pose 0.109° / 0.52 mm → 0.056° / 0.31 mm (sim seed 2: 0.059° / 0.63 mm
/// → 0.042° / 0.22 mm); the bench's pairwise stage 7 % slower (the projection is built once per view,
/// also when the noise test then leaves the views alone: 15-20 % on the Redwood frames).
pub fn denoised_cellscan(base: CellscanParams) -> CellscanParams {
    CellscanParams {
        denoise_min_noise: Some(0.1),
        prepare: PrepareParams {
            denoise_finest: true,
            ..base.prepare
        },
        ..base
    }
}

impl Default for PairParams {
    fn default() -> Self {
        Self {
            overlap_dist_m: 0.02,
            min_overlap: 0.1,
            min_fitness: 0.3,
            edge_sigma_m: 0.0002,
            overlap_samples: 2000,
            max_neighbours: Some(8),
            align: AlignParams::default(),
            wide_first_stage: false,
        }
    }
}

/// What became of a pair.
#[derive(Debug, Clone, PartialEq)]
pub enum EdgeStatus {
    /// Used by the pose graph and kept by it.
    Kept,
    /// Registered, but with a fitness below `min_fitness`.
    LowFitness,
    /// The registration failed (the reason).
    Failed(String),
    /// Pruned by the pose graph (inconsistent with the other edges and the priors).
    Pruned,
}

/// One pair of overlapping views and its registration.
#[derive(Debug, Clone, PartialEq)]
pub struct PairEdge {
    /// Target view.
    pub i: usize,
    /// Source view.
    pub j: usize,
    /// Overlap ratio at the starting poses.
    pub overlap: f64,
    /// The registered `camera_i_from_camera_j`.
    pub i_from_j: Iso3,
    /// Fitness of the registration (inliers / source points).
    pub fitness: f64,
    /// RMSE of the registration's inlier pairs, metres.
    pub rmse_m: f64,
    /// ICP iterations.
    pub iterations: u32,
    /// The information matrix given to the pose graph (scaled; see the module doc).
    pub information: Mat6,
    /// The registration's own information along its best-constrained translation, 1/m² (0 when it
    /// failed): how much the pair says compared with the others.
    pub strength: f64,
    /// What became of it.
    pub status: EdgeStatus,
}

fn grown(b: &Aabb, d: f64) -> Aabb {
    let g = cellscan_geom::Vec3::repeat(d);
    Aabb {
        min: b.min - g,
        max: b.max + g,
    }
}

fn boxes_meet(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|k| a.min[k] <= b.max[k] && b.min[k] <= a.max[k])
}

/// The fraction of `sample` within `dist` of the points indexed by `tree`.
fn near_fraction(sample: &[cellscan_geom::Point3f], tree: &KdTree, dist: f32) -> f64 {
    if sample.is_empty() {
        return 0.0;
    }
    let near = sample
        .iter()
        .filter(|p| tree.nearest_within(p, dist).is_some())
        .count();
    near as f64 / sample.len() as f64
}

/// The overlapping pairs `(i, j, ratio)`, `i < j`, of clouds in the world frame.
pub fn find_overlaps(
    clouds_in_world: &[PointCloud],
    params: &PairParams,
) -> Vec<(usize, usize, f64)> {
    let d = params.overlap_dist_m;
    let boxes: Vec<Option<Aabb>> = clouds_in_world
        .iter()
        .map(|c| c.aabb().map(|b| grown(&b, d)))
        .collect();
    let trees: Vec<Option<KdTree>> = clouds_in_world
        .par_iter()
        .map(|c| KdTree::build(&c.positions).ok())
        .collect();
    let samples: Vec<Vec<cellscan_geom::Point3f>> = clouds_in_world
        .iter()
        .map(|c| {
            let step = (c.len() / params.overlap_samples.max(1)).max(1);
            c.positions.iter().step_by(step).copied().collect()
        })
        .collect();
    let n = clouds_in_world.len();
    let candidates: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .filter(|&(i, j)| matches!((&boxes[i], &boxes[j]), (Some(a), Some(b)) if boxes_meet(a, b)))
        .collect();
    candidates
        .par_iter()
        .filter_map(|&(i, j)| {
            let (ti, tj) = (trees[i].as_ref()?, trees[j].as_ref()?);
            let ratio = near_fraction(&samples[j], ti, d as f32).max(near_fraction(
                &samples[i],
                tj,
                d as f32,
            ));
            (ratio >= params.min_overlap).then_some((i, j, ratio))
        })
        .collect()
}

/// The information `h` scaled so that its best-constrained translation has standard deviation `sigma_m`.
fn scaled_information(h: &Mat6, sigma_m: f64) -> Option<(Mat6, f64)> {
    let sym = (h + h.transpose()) * 0.5;
    let tt: Mat3 = sym.fixed_view::<3, 3>(3, 3).into_owned();
    let lmax = tt.symmetric_eigenvalues().max();
    (lmax.is_finite() && lmax > 0.0 && sym.iter().all(|x| x.is_finite()))
        .then(|| (sym / (lmax * sigma_m * sigma_m), lmax))
}

/// Each view's cellscan ICP pyramid, built once for all its pairs (cellscan ICP only): one voxel
/// ladder for every view, from `cellscan.voxel_m` or the median of the views' median spacings.
/// `None` (then each pair builds its own) for other methods or when a pyramid cannot be built.
///
/// The finest level is voxel-averaged again at that spacing and its normals estimated anew, even
/// for preprocessed views that have normals: using such a view as it is was measured worse (the
/// peer benchmark's 4-view panel chain, with the former `examples/peer_multiway.rs`: 0.17-0.25 deg /
/// 1.0-1.4 mm worst view against 0.05-0.09 deg / 0.61 mm), for a saving of about 1 s of 30 on the
/// `multiview` bench.
pub(crate) fn view_pyramids(clouds: &[PointCloud], params: &PairParams) -> Option<Vec<Pyramid>> {
    let c = &params.align.cellscan;
    if params.align.method != Method::Cellscan {
        return None;
    }
    let v = c.voxel_m.or(params.align.voxel_m).unwrap_or_else(|| {
        let mut spacing: Vec<f64> = clouds
            .par_iter()
            .filter_map(|cl| {
                let tree = KdTree::build(&cl.positions).ok()?;
                median_spacing_m(cl, &tree)
            })
            .collect();
        spacing.sort_by(f64::total_cmp);
        spacing.get(spacing.len() / 2).copied().unwrap_or(0.0)
    });
    if !(v.is_finite() && v > 0.0) {
        return None;
    }
    let p = PyramidParams {
        voxels_m: c.voxels_m(v),
        needs: Attributes {
            normals: true,
            covariances: c.fine_residual == FineResidual::Gicp,
            ..Attributes::default()
        },
        prepare: c.prepare,
    };
    clouds
        .par_iter()
        .map(|cl| Pyramid::build(cl, &p))
        .collect::<Result<Vec<_>, _>>()
        .ok()
}

/// cellscan ICP of one pair on the views' pyramids, skipping coarse levels too small in either,
/// the first level used bounded at the local bound (unless [`PairParams::wide_first_stage`]).
/// `near`: the start is already close (a refining pass), so the coarsest level is skipped too and
/// the first level used is bounded at its own `dist_factor` voxels.
fn align_on_pyramids(
    t: &Pyramid,
    s: &Pyramid,
    init: Iso3,
    params: &PairParams,
    near: bool,
) -> Result<cellscan_register::RegistrationResult, cellscan_register::Error> {
    let c = &params.align.cellscan;
    let min = c.min_level_points;
    let n = t.levels.len().min(s.levels.len());
    let mut skip = 0;
    while skip + 1 < n
        && (t.levels[skip].prepared.cloud.len() < min || s.levels[skip].prepared.cloud.len() < min)
    {
        skip += 1;
    }
    let mut local = None;
    if near && c.max_dist_m.is_none() {
        if skip + 1 < n {
            skip += 1;
        }
        let v = t.levels[skip].voxel_m.max(s.levels[skip].voxel_m);
        local = (v > 0.0).then(|| CellscanParams {
            max_dist_m: Some(c.dist_factor * v),
            ..c.clone()
        });
    } else if !params.wide_first_stage && c.max_dist_m.is_none() {
        let v = t.levels[skip].voxel_m.max(s.levels[skip].voxel_m);
        local = (v > 0.0).then(|| CellscanParams {
            max_dist_m: Some(local_bound_m(v)),
            ..c.clone()
        });
    }
    let c = local.as_ref().unwrap_or(c);
    if skip == 0 {
        return align_cellscan_pyramids(t, s, init, c);
    }
    let trim = |p: &Pyramid| Pyramid {
        levels: p.levels[skip..].to_vec(),
    };
    align_cellscan_pyramids(&trim(t), &trim(s), init, c)
}

/// Registers each overlapping pair (clouds in their camera frames, with their starting poses);
/// `progress` advances once per pair.
pub fn register_pairs(
    clouds_in_camera: &[PointCloud],
    start_world_from_camera: &[Iso3],
    overlaps: &[(usize, usize, f64)],
    params: &PairParams,
    progress: &dyn Progress,
) -> Vec<PairEdge> {
    let pyramids = view_pyramids(clouds_in_camera, params);
    register_pairs_on(
        clouds_in_camera,
        pyramids.as_deref(),
        start_world_from_camera,
        overlaps,
        params,
        false,
        progress,
    )
}

/// [`register_pairs`] on pyramids built once ([`view_pyramids`]; `None`: each pair builds its own);
/// `near`: the starts are close (see `align_on_pyramids`).
pub(crate) fn register_pairs_on(
    clouds_in_camera: &[PointCloud],
    pyramids: Option<&[Pyramid]>,
    start_world_from_camera: &[Iso3],
    overlaps: &[(usize, usize, f64)],
    params: &PairParams,
    near: bool,
    progress: &dyn Progress,
) -> Vec<PairEdge> {
    overlaps
        .par_iter()
        .map(|&(i, j, overlap)| {
            let init = start_world_from_camera[i].inverse() * start_world_from_camera[j];
            let mut edge = PairEdge {
                i,
                j,
                overlap,
                i_from_j: init,
                fitness: 0.0,
                rmse_m: f64::NAN,
                iterations: 0,
                information: Mat6::zeros(),
                strength: 0.0,
                status: EdgeStatus::Kept,
            };
            let registered = match pyramids {
                Some(p) => align_on_pyramids(&p[i], &p[j], init, params, near),
                None => align(
                    &clouds_in_camera[i],
                    &clouds_in_camera[j],
                    init,
                    &params.align,
                ),
            };
            match registered {
                Ok(r) => {
                    edge.i_from_j = r.target_from_source;
                    edge.fitness = r.fitness;
                    edge.rmse_m = r.rmse_m;
                    edge.iterations = r.iterations;
                    match scaled_information(&r.information, params.edge_sigma_m) {
                        Some((info, strength)) => {
                            edge.information = info;
                            edge.strength = strength;
                        }
                        None => {
                            edge.status = EdgeStatus::Failed("no usable information matrix".into())
                        }
                    }
                    if edge.status == EdgeStatus::Kept && r.fitness < params.min_fitness {
                        edge.status = EdgeStatus::LowFitness;
                    }
                }
                Err(e) => edge.status = EdgeStatus::Failed(e.to_string()),
            }
            progress.advance();
            edge
        })
        .collect()
}
