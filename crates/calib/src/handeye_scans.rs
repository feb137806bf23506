//! Target-free hand-eye calibration: scans of any fixed object from several robot poses.
//!
//! 1. Each view is loaded and preprocessed in its camera frame (cellscan-recon's range crop, voxel
//!    average, outlier removal, normals).
//! 2. The rig's guess of X (the view set's `flange_from_camera` or `base_from_camera`, e.g. from the
//!    mounting drawing) and the flange poses place the views; views that overlap there are registered
//!    pairwise with cellscan ICP, and a pose graph over those edges (no robot priors) makes the camera
//!    motions consistent.
//! 3. The camera poses of the graph act as target observations (the "target" is the graph's frame),
//!    so the stations go through [`crate::calibrate`]: every closed-form AX = XB solver, the robust
//!    refinement, residuals and warnings.
//! 4. X is refined jointly with the multi-view registration ([`refine_from_scans`]): point-to-plane
//!    residuals between the overlapping scans, every camera placed by `hand_i · X`, the robot poses fixed.
//!
//! Step 3 alone inherits the pairwise registrations' errors and is only as good as the motions'
//! rotations allow; step 4 uses every point of every overlap for the six numbers of X.

use crate::error::CalibError;
use crate::handeye::{HandEyeParams, HandEyeReport, calibrate};
use crate::scan_refine::{JointParams, JointResult, refine_from_scans};
use crate::station::{HandEye, Mount, Station};
use cellscan_cloud::PointCloud;
use cellscan_geom::Iso3;
use cellscan_recon::{
    Edge, EdgeStatus, NoProgress, PairEdge, PairParams, PoseGraph, PoseGraphParams, Rig, ViewSet,
    find_overlaps, optimize, preprocess_view, register_pairs,
};
use rayon::prelude::*;

/// Parameters of [`calibrate_from_scans`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScanParams {
    /// Voxel size of the per-view downsampling when the view set gives none, metres. Default 0.003.
    pub voxel_m: f64,
    /// Overlaps and pairwise registration (cellscan ICP by default).
    pub pairs: PairParams,
    /// The pose graph over the pairwise edges.
    pub graph: PoseGraphParams,
    /// The AX = XB stage on the graph's camera poses.
    pub handeye: HandEyeParams,
    /// The joint refinement; `None` stops after AX = XB.
    pub joint: Option<JointParams>,
}

impl Default for ScanParams {
    fn default() -> Self {
        Self {
            voxel_m: 0.003,
            pairs: PairParams::default(),
            graph: PoseGraphParams::default(),
            handeye: HandEyeParams::default(),
            joint: Some(JointParams::default()),
        }
    }
}

/// The answer of [`calibrate_from_scans`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScanReport {
    /// The final answer. Its target transform is the anchor view's camera pose (`base_from_camera`
    /// of that view eye-in-hand, `flange_from_camera` eye-to-hand): the scans have no target.
    pub hand_eye: HandEye,
    /// The rig's guess the views were placed with.
    pub start: Iso3,
    /// The AX = XB stage (stations = the anchor's component of the pose graph, in view order).
    pub from_motions: HandEyeReport,
    /// The joint refinement, when it ran.
    pub joint: Option<JointResult>,
    /// Every registered pair (status `Pruned` when the pose graph dropped it).
    pub edges: Vec<PairEdge>,
    /// The view the graph was anchored at (the one with the most kept edges).
    pub anchor: usize,
    /// The views used (connected to the anchor by kept edges); `from_motions`' station `k` is `used[k]`.
    pub used: Vec<usize>,
    /// Points per view after preprocessing.
    pub points: Vec<usize>,
}

fn scans_err(what: impl Into<String>, reason: impl ToString) -> CalibError {
    CalibError::Scans {
        what: what.into(),
        reason: reason.to_string(),
    }
}

/// The mount and the guess of X the rig gives.
fn rig_guess(set: &ViewSet) -> Result<(Mount, Iso3), CalibError> {
    match set.rig {
        Rig::EyeInHand {
            flange_from_camera, ..
        } => Ok((Mount::EyeInHand, flange_from_camera)),
        Rig::EyeToHand { base_from_camera } => Ok((Mount::EyeToHand, base_from_camera)),
        Rig::World => Err(scans_err(
            "rig",
            "the views give camera poses, not flange poses: hand-eye from scans needs `flange_from_camera` \
             (eye-in-hand) or `base_from_camera` (eye-to-hand) as a starting guess and a `base_from_flange` per view",
        )),
    }
}

/// The views joined to `anchor` by kept edges, in view order.
fn component(n: usize, anchor: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut seen = vec![false; n];
    seen[anchor] = true;
    let mut stack = vec![anchor];
    while let Some(v) = stack.pop() {
        for &(i, j) in edges {
            for (a, b) in [(i, j), (j, i)] {
                if a == v && !seen[b] {
                    seen[b] = true;
                    stack.push(b);
                }
            }
        }
    }
    (0..n).filter(|&k| seen[k]).collect()
}

/// Reads a view set file (JSON or TOML, the `cellscan reconstruct` format) for [`calibrate_from_scans`].
///
/// # Errors
/// [`CalibError::Scans`] naming the file and what cellscan-recon found wrong in it.
pub fn load_scans(path: &std::path::Path) -> Result<ViewSet, CalibError> {
    // cellscan-recon's errors already name the file (and the place in it).
    ViewSet::load(path).map_err(|e| scans_err("view set", e))
}

/// Calibrates the camera from scans of a fixed object (see the module doc). The view set's rig says
/// the mount and gives the starting X; every view needs its `base_from_flange`.
///
/// # Errors
/// [`CalibError::Scans`] for a rig without robot poses, fewer than 3 views, a view without
/// `base_from_flange`, a view that cannot be read or keeps too few points, or too few views
/// registered to each other; the errors of [`calibrate`] for the AX = XB stage.
pub fn calibrate_from_scans(set: &ViewSet, params: &ScanParams) -> Result<ScanReport, CalibError> {
    let (mount, start) = rig_guess(set)?;
    let n = set.views.len();
    if n < 3 {
        let file = set
            .file
            .as_ref()
            .map_or_else(|| "views".to_string(), |f| f.display().to_string());
        return Err(scans_err(
            file,
            format!("{n} views, at least 3 are needed (robot poses rotating about different axes)"),
        ));
    }
    let flange: Vec<Iso3> = set
        .views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            v.base_from_flange.ok_or_else(|| {
                scans_err(
                    format!("views[{k}] ({})", v.name),
                    "no base_from_flange (the robot pose of the view)",
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let hand: Vec<Iso3> = flange
        .iter()
        .map(|h| match mount {
            Mount::EyeInHand => *h,
            Mount::EyeToHand => h.inverse(),
        })
        .collect();
    let clouds: Vec<PointCloud> = (0..n)
        .into_par_iter()
        .map(|k| {
            let what = format!("view {k} ({})", set.views[k].name);
            let raw = set.load_view(k).map_err(|e| scans_err(&what, e))?;
            preprocess_view(&raw, &set.preprocess, Some(params.voxel_m), &what)
                .map_err(|e| scans_err(&what, e))
        })
        .collect::<Result<_, _>>()?;
    let starts: Vec<Iso3> = hand.iter().map(|h| h * start).collect();
    let placed: Vec<PointCloud> = clouds
        .iter()
        .zip(&starts)
        .map(|(c, p)| c.transformed(p))
        .collect();
    let overlaps = find_overlaps(&placed, &params.pairs);
    let mut edges = register_pairs(&clouds, &starts, &overlaps, &params.pairs, &NoProgress);
    let usable: Vec<usize> = (0..edges.len())
        .filter(|&k| edges[k].status == EdgeStatus::Kept)
        .collect();
    let mut degree = vec![0usize; n];
    for &k in &usable {
        degree[edges[k].i] += 1;
        degree[edges[k].j] += 1;
    }
    // The first view with the most edges (max_by_key would take the last).
    let anchor = (0..n).fold(0, |best, k| if degree[k] > degree[best] { k } else { best });
    let graph = PoseGraph {
        nodes: starts.clone(),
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
        fixed: Some(anchor),
    };
    let solved = optimize(&graph, &params.graph).map_err(|e| scans_err("pose graph", e))?;
    let mut kept_pairs = Vec::new();
    for (slot, &k) in usable.iter().enumerate() {
        if solved.kept[slot] {
            kept_pairs.push((edges[k].i, edges[k].j));
        } else {
            edges[k].status = EdgeStatus::Pruned;
        }
    }
    let used = component(n, anchor, &kept_pairs);
    if used.len() < 3 {
        return Err(scans_err(
            "views",
            format!(
                "only {} views are registered to each other ({} overlapping pairs, {} kept): \
                 check the starting hand-eye guess and the overlaps",
                used.len(),
                overlaps.len(),
                kept_pairs.len()
            ),
        ));
    }
    // The graph's frame plays the target: camera_from_target = (graph_from_camera)⁻¹.
    let stations: Vec<Station> = used
        .iter()
        .map(|&k| Station {
            base_from_flange: flange[k],
            camera_from_target: solved.nodes[k].inverse(),
        })
        .collect();
    let from_motions = calibrate(&stations, mount, &params.handeye)?;
    let x1 = from_motions.hand_eye.camera_transform();
    let joint = params.joint.map(|jp| {
        let pairs: Vec<(usize, usize)> = kept_pairs
            .iter()
            .copied()
            .filter(|(i, j)| used.contains(i) && used.contains(j))
            .collect();
        refine_from_scans(&clouds, &hand, &pairs, x1, &jp)
    });
    let x = joint.as_ref().map_or(x1, |j| j.x);
    Ok(ScanReport {
        hand_eye: HandEye::from_chain(mount, x, hand[anchor] * x),
        start,
        from_motions,
        joint,
        edges,
        anchor,
        used,
        points: clouds.iter().map(PointCloud::len).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn component_follows_edges_both_ways() {
        assert_eq!(component(5, 2, &[(0, 1), (1, 2), (3, 4)]), vec![0, 1, 2]);
        assert_eq!(component(3, 0, &[]), vec![0]);
    }

    #[test]
    fn a_world_rig_is_refused() {
        let set = ViewSet::from_clouds(vec![]);
        let e = calibrate_from_scans(&set, &ScanParams::default()).unwrap_err();
        assert!(e.to_string().contains("flange"), "{e}");
    }
}
