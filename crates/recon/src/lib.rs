//! Multi-view reconstruction: view sets, pairwise edges, a pose graph on SE(3), and fusion.
//!
//! [`reconstruct`] runs the pipeline on a [`ViewSet`] (read from a JSON or TOML file by
//! [`ViewSet::load`], format in the crate README): each view is loaded and preprocessed in its camera
//! frame ([`preprocess_view`]); views that overlap at their starting poses are registered pairwise
//! ([`find_overlaps`], [`register_pairs`]); a pose graph over those edges, with the robot's poses as
//! priors, spreads the error ([`optimize`]); the views are fused into one model ([`fuse`]).
//!
//! The pose graph ([`PoseGraph`], [`optimize`]) is generic over what a node is, so hand-eye calibration
//! can reuse it: nodes are `world_from_node`, edges `i_from_j` with a 6x6 information matrix, and priors
//! are unary measurements of a node's pose (the robot's).

mod edge_kernel;
mod edge_selection;
mod error;
mod fusion;
mod graph_check;
mod pairwise;
mod pose_graph;
mod preprocess;
mod progress;
mod reconstruct;
mod report;
mod se3_jacobian;
mod view_set;
mod view_set_file;

pub use edge_kernel::EdgeKernel;
pub use edge_selection::select_edges;
pub use error::Error;
pub use fusion::{FusionParams, fit_to_model, fuse};
pub use graph_check::GraphError;
pub use pairwise::{
    EdgeStatus, PairEdge, PairParams, denoised_cellscan, find_overlaps, register_pairs,
};
pub use pose_graph::{
    Edge, GraphStop, PoseGraph, PoseGraphParams, PoseGraphResult, Prior, edge_residual, optimize,
    prior_residual,
};
pub use preprocess::{MIN_VIEW_POINTS, preprocess_points, preprocess_view};
pub use progress::{NoProgress, Progress, Stage};
pub use reconstruct::{
    ReconParams, Reconstruction, Timing, ViewResult, reconstruct, reconstruct_with_progress,
};
pub use se3_jacobian::{adjoint, se3_left_jacobian_inv, se3_right_jacobian_inv};
pub use view_set::{Preprocess, RAY_PLANE_RADIUS_VOXELS, Rig, ViewSet, ViewSource, ViewSpec};
