//! The whole reconstruction: load and preprocess the views, register the overlapping pairs, optimise
//! the pose graph (edges + the robot's poses as priors), fuse.

use crate::edge_selection::select_edges;
use crate::fusion::{FusionParams, fit_to_model, fuse};
use crate::pairwise::{
    EdgeStatus, PairEdge, PairParams, denoised_cellscan, find_overlaps, register_pairs_on,
    view_pyramids,
};
use crate::{
    Edge, Error, NoProgress, PoseGraph, PoseGraphParams, PoseGraphResult, Prior, Progress, Stage,
    ViewSet, optimize, preprocess_points, preprocess_view,
};
use cellscan_cloud::{KdTree, PointCloud};
use cellscan_geom::{Iso3, pose_difference};
use cellscan_register::Method;
use rayon::prelude::*;
use std::time::Instant;

/// Everything [`reconstruct`] needs besides the views; `Default` is the recommended set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconParams {
    /// Preprocessing voxel when the view set gives none, metres. Default 0.003.
    pub voxel_m: f64,
    /// Overlaps and pairwise registration.
    pub pairs: PairParams,
    /// The pose graph solver.
    pub graph: PoseGraphParams,
    /// The robot poses' uncertainty `(rotation rad, translation m)` for the priors; `None`: no priors
    /// (then `anchor` is fixed). Default 2° and 10 mm: a view set's starts carry the hand-eye
    /// guess's error too (a few degrees and a centimetre from a drawing), and priors surer than the
    /// starts pull the views towards them in the directions the pairs constrain least (8 views at
    /// 848x480 started up to 3° / 10 mm off, seeds 11-14: worst relative translation 0.32-0.48 mm
    /// with 1° / 5 mm, 0.24-0.42 mm with 2° / 10 mm, 0.22-0.40 mm with no priors). A view no pair
    /// constrains still stays where the robot put it.
    pub prior_sigma: Option<(f64, f64)>,
    /// A view held at its starting pose. Default `None` (the priors anchor the model).
    pub anchor: Option<usize>,
    /// Re-register the pairs whose measurement differs from the solved graph by more than
    /// `(rotation rad, translation m)` (and those that failed or were pruned), from the graph's
    /// poses, then solve again; `None`: one pass. Default 0.2° and 1 mm.
    pub refine: Option<(f64, f64)>,
    /// At most this many such passes (each re-registers only the pairs that still disagree, from a
    /// new start). Default 3.
    pub refine_passes: usize,
    /// Fail with [`Error::NotConnected`] when some views overlap no other. Default `false`: they stay
    /// at their starting pose and are reported as isolated.
    pub require_connected: bool,
    /// Fusion.
    pub fusion: FusionParams,
}

impl Default for ReconParams {
    fn default() -> Self {
        let mut pairs = recon_pairs();
        // Between a depth camera's noisy views the matches follow the noise: see `denoised_cellscan`.
        pairs.align.cellscan = denoised_cellscan(pairs.align.cellscan);
        Self {
            voxel_m: 0.003,
            pairs,
            graph: PoseGraphParams::default(),
            prior_sigma: Some((2f64.to_radians(), 0.01)),
            anchor: None,
            refine: Some((0.2f64.to_radians(), 0.001)),
            refine_passes: 3,
            require_connected: false,
            fusion: FusionParams::default(),
        }
    }
}

/// The pairwise stage of [`ReconParams::default`]: [`PairParams::default`] with cellscan ICP's finest
/// stage stopping at steps of 1e-2 voxel instead of 1e-3, and its coarse stages at 5e-2 instead of
/// 1e-2. A depth camera's noise (about 1 mm at 0.35 m for a D435) leaves a pair's ICP minimum
/// uncertain by tens of micrometres at least, so the last tenths of the finest stage's iterations
/// only walk about inside that uncertainty (measured on the `multiview` bench's pairs: the same
/// errors to the truth, 1.5x faster); a coarse stage only has to land well inside the next stage's
/// bound (3 of its voxels), and 5e-2 of a coarse voxel is 1/20 of that (bench: 1845 -> 1464
/// iterations, worst pose 0.100° / 0.50 mm -> 0.102° / 0.50 mm; 8-view seeds 11-14 within their
/// noise, mean worst rotation 0.170° -> 0.162°).
fn recon_pairs() -> PairParams {
    let mut p = PairParams::default();
    p.align.cellscan.fine_tolerance = 1e-2;
    p.align.cellscan.coarse_tolerance = 5e-2;
    p
}

/// One view's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewResult {
    /// Its name.
    pub name: String,
    /// Points after preprocessing.
    pub points: usize,
    /// The starting pose.
    pub start_world_from_camera: Iso3,
    /// The refined pose.
    pub world_from_camera: Iso3,
    /// The correction's rotation (refined vs start), radians.
    pub correction_rad: f64,
    /// The correction's translation, metres.
    pub correction_m: f64,
    /// Fitness against the fused model.
    pub fitness: f64,
    /// RMSE against the fused model, metres.
    pub rmse_m: f64,
    /// No kept edge joins it to another view: it stayed where the robot put it.
    pub isolated: bool,
}

/// Seconds spent per stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timing {
    /// Loading and preprocessing the views.
    pub preprocess_s: f64,
    /// Finding the overlaps and registering the pairs (both passes).
    pub pairwise_s: f64,
    /// The pose graph.
    pub graph_s: f64,
    /// Fusion.
    pub fusion_s: f64,
    /// Pair registrations, both passes.
    pub registrations: usize,
}

/// What [`reconstruct`] returns.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// The fused model, world frame, metres.
    pub model: PointCloud,
    /// Per view, in the set's order.
    pub views: Vec<ViewResult>,
    /// Every registered pair.
    pub edges: Vec<PairEdge>,
    /// The pose graph's result (its nodes are the views, its edges the usable pairs).
    pub graph: PoseGraphResult,
    /// Time per stage.
    pub timing: Timing,
}

/// Views joined to no other by a kept edge.
fn isolated(n: usize, edges: &[PairEdge]) -> Vec<bool> {
    let mut alone = vec![true; n];
    for e in edges.iter().filter(|e| e.status == EdgeStatus::Kept) {
        alone[e.i] = false;
        alone[e.j] = false;
    }
    alone
}

/// The pose graph over the kept `edges` (priors at `starts`), solved from `init`; edges the graph
/// prunes are marked so.
fn solve_graph(
    starts: &[Iso3],
    init: &[Iso3],
    edges: &mut [PairEdge],
    params: &ReconParams,
) -> Result<PoseGraphResult, Error> {
    let usable: Vec<usize> = (0..edges.len())
        .filter(|&k| edges[k].status == EdgeStatus::Kept)
        .collect();
    let mut graph = PoseGraph {
        nodes: init.to_vec(),
        edges: usable
            .iter()
            .map(|&k| Edge {
                i: edges[k].i,
                j: edges[k].j,
                i_from_j: edges[k].i_from_j,
                information: edges[k].information,
                robust: true,
            })
            .collect(),
        priors: vec![],
        fixed: params.anchor,
    };
    match params.prior_sigma {
        Some((rot, trans)) => {
            graph.priors = (0..starts.len())
                .map(|k| Prior::isotropic(k, starts[k], rot, trans))
                .collect();
        }
        None => graph.fixed = Some(params.anchor.unwrap_or(0)),
    }
    let result = optimize(&graph, &params.graph)?;
    for (slot, &k) in usable.iter().enumerate() {
        if !result.kept[slot] {
            edges[k].status = EdgeStatus::Pruned;
        }
    }
    Ok(result)
}

/// Reconstructs `set` (see the crate doc).
///
/// # Errors
/// A view that cannot be read or keeps too few points (naming it), [`Error::NotConnected`] with
/// `require_connected`, an invalid parameter, or a fusion that keeps too few points.
pub fn reconstruct(set: &ViewSet, params: &ReconParams) -> Result<Reconstruction, Error> {
    reconstruct_with_progress(set, params, &NoProgress)
}

/// [`reconstruct`], reporting each stage's progress to `progress`.
///
/// # Errors
/// As [`reconstruct`].
pub fn reconstruct_with_progress(
    set: &ViewSet,
    params: &ReconParams,
    progress: &dyn Progress,
) -> Result<Reconstruction, Error> {
    let n = set.views.len();
    if n == 0 {
        return Err(Error::InvalidParameter {
            name: "views",
            reason: "the set has no views".into(),
        });
    }
    if !(params.voxel_m.is_finite() && params.voxel_m > 0.0) {
        return Err(Error::InvalidParameter {
            name: "voxel_m",
            reason: format!("{} m", params.voxel_m),
        });
    }
    if let Some(a) = params.anchor.filter(|&a| a >= n) {
        return Err(Error::InvalidParameter {
            name: "anchor",
            reason: format!("view {a} of {n}"),
        });
    }
    let t0 = Instant::now();
    progress.start(Stage::Preprocess, n as u64);
    // cellscan ICP estimates normals on each level of its pyramids, and fusion orients the model
    // by the cameras: the views' own normals are needed only by the other methods.
    let preprocess = if params.pairs.align.method == Method::Cellscan {
        preprocess_points
    } else {
        preprocess_view
    };
    let clouds: Vec<PointCloud> = (0..n)
        .into_par_iter()
        .map(|k| {
            let what = format!("view {k} ({})", set.views[k].name);
            let raw = set.load_view(k)?;
            let cloud = preprocess(&raw, &set.preprocess, Some(params.voxel_m), &what);
            progress.advance();
            cloud
        })
        .collect::<Result<_, _>>()?;
    let starts: Vec<Iso3> = set.views.iter().map(|v| v.world_from_camera).collect();
    let t1 = Instant::now();
    let in_world: Vec<PointCloud> = clouds
        .iter()
        .zip(&starts)
        .map(|(c, p)| c.transformed(p))
        .collect();
    let overlaps = select_edges(n, &find_overlaps(&in_world, &params.pairs), &params.pairs);
    progress.start(Stage::Pairwise, overlaps.len() as u64);
    let pyramids = view_pyramids(&clouds, &params.pairs);
    let mut edges = register_pairs_on(
        &clouds,
        pyramids.as_deref(),
        &starts,
        &overlaps,
        &params.pairs,
        false,
        progress,
    );
    let t2 = Instant::now();
    progress.start(Stage::Graph, 1);
    let mut result = solve_graph(&starts, &starts, &mut edges, params)?;
    progress.advance();
    let mut second_pass_s = 0.0;
    let mut registrations = edges.len();
    if let Some((rot, trans)) = params.refine {
        // Pairs that the graph disagrees with (or that failed, or were pruned) are registered again
        // from the graph's poses: a pair that fell into a local minimum from a poor start gets a
        // second chance from a start a few tenths of a degree off, then the graph is solved again.
        // Again while the graph moves: once a wrong pair is registered anew, the graph it bent
        // straightens, and the pairs it had dragged along disagree in turn. A pair is not redone from
        // about the same start as its last registration (it would give the same answer).
        let mut last_start: Vec<Iso3> = edges
            .iter()
            .map(|e| starts[e.i].inverse() * starts[e.j])
            .collect();
        for _ in 0..params.refine_passes {
            let redo: Vec<usize> = (0..edges.len())
                .filter(|&k| {
                    let e = &edges[k];
                    let g = result.nodes[e.i].inverse() * result.nodes[e.j];
                    let d = pose_difference(&e.i_from_j, &g);
                    let moved = pose_difference(&last_start[k], &g);
                    (e.status != EdgeStatus::Kept
                        || d.rotation_rad > rot
                        || d.translation_m > trans)
                        && (moved.rotation_rad > 0.5 * rot || moved.translation_m > 0.5 * trans)
                })
                .collect();
            if redo.is_empty() {
                break;
            }
            let pairs: Vec<(usize, usize, f64)> = redo
                .iter()
                .map(|&k| (edges[k].i, edges[k].j, edges[k].overlap))
                .collect();
            progress.start(Stage::Pairwise, pairs.len() as u64);
            let t = Instant::now();
            let again = register_pairs_on(
                &clouds,
                pyramids.as_deref(),
                &result.nodes,
                &pairs,
                &params.pairs,
                true,
                progress,
            );
            second_pass_s += t.elapsed().as_secs_f64();
            registrations += again.len();
            for e in &mut edges {
                if e.status == EdgeStatus::Pruned {
                    e.status = EdgeStatus::Kept;
                }
            }
            for (&k, new) in redo.iter().zip(again) {
                last_start[k] = result.nodes[new.i].inverse() * result.nodes[new.j];
                edges[k] = new;
            }
            progress.start(Stage::Graph, 1);
            result = solve_graph(&starts, &result.nodes, &mut edges, params)?;
            progress.advance();
        }
    }
    let alone = isolated(n, &edges);
    if params.require_connected && alone.iter().any(|&a| a) && n > 1 {
        let names = (0..n)
            .filter(|&k| alone[k])
            .map(|k| set.views[k].name.clone())
            .collect();
        return Err(Error::NotConnected { names });
    }
    // An isolated view without priors has nothing to move it: it stays at its start (it did).
    let poses = result.nodes.clone();
    let t3 = Instant::now();
    progress.start(Stage::Fusion, 1);
    let voxel = set.preprocess.voxel_m.unwrap_or(params.voxel_m);
    let model = fuse(&clouds, &poses, &params.fusion, voxel)?;
    let model_index = KdTree::build(&model.positions).map_err(|_| Error::TooFewPoints {
        what: "fusion".into(),
        points: model.len(),
        needed: 1,
    })?;
    let views = (0..n)
        .into_par_iter()
        .map(|k| {
            let d = pose_difference(&poses[k], &starts[k]);
            let (fitness, rmse_m) = fit_to_model(&clouds[k], &poses[k], &model_index, 2.0 * voxel);
            ViewResult {
                name: set.views[k].name.clone(),
                points: clouds[k].len(),
                start_world_from_camera: starts[k],
                world_from_camera: poses[k],
                correction_rad: d.rotation_rad,
                correction_m: d.translation_m,
                fitness,
                rmse_m,
                isolated: alone[k],
            }
        })
        .collect();
    progress.advance();
    let t4 = Instant::now();
    let timing = Timing {
        preprocess_s: (t1 - t0).as_secs_f64(),
        pairwise_s: (t2 - t1).as_secs_f64() + second_pass_s,
        graph_s: (t3 - t2).as_secs_f64() - second_pass_s,
        fusion_s: (t4 - t3).as_secs_f64(),
        registrations,
    };
    Ok(Reconstruction {
        model,
        views,
        edges,
        graph: result,
        timing,
    })
}
