//! Registration: the ICP family (point-to-point, point-to-plane, symmetric point-to-plane, GICP,
//! colored ICP), robust kernels, Gauss-Newton and Levenberg-Marquardt on SE(3), multi-scale schedules,
//! closed-form Umeyama, and cellscan ICP, the default method.
//!
//! The pieces follow STYLE.md §4: a [`CorrespondenceSearch`] on an index the caller builds once, a
//! [`Factor`] that is a pure function of one pair (each tested against finite differences), a
//! [`RobustKernel`] wrapping it ([`Robust`]), a [`LinearSystem`] summed in a fixed order (the result is
//! bit-identical for any number of threads), a [`Solver`] and a [`Convergence`] rule that says why it
//! stopped. [`Registration`] composes them with generics; [`align`] is the enum-driven entry point.
//!
//! Conventions: `target_from_source` maps source points into the target frame; arguments are
//! `(target, source, init_target_from_source)`; the update is the right perturbation
//! `T ← T · exp(δ)`, `δ = [ω; v]`; lengths are metres.

mod align;
mod anderson;
mod annealed;
mod border;
mod cellscan_fine;
mod cellscan_icp;
mod cellscan_stage;
mod checker;
mod clearance;
mod clouds;
mod colored;
mod convergence;
mod correspondence;
mod denoise;
mod error;
mod estimator;
mod factor;
mod feature_match;
mod fgr;
mod fpfh;
mod gicp;
mod global;
mod linear_system;
mod multi_scale;
mod point_to_plane;
mod point_to_point;
mod problem;
mod ransac;
mod registration;
mod result;
mod robust_kernel;
mod solver;
mod symmetric;
mod umeyama;
mod validate;

pub use align::{AlignParams, Kernel, Method, SolverKind, align, align_prepared};
pub use cellscan_icp::{
    CellscanParams, FineResidual, align_cellscan, align_cellscan_pyramids, local_bound_m,
    median_spacing_m,
};
pub use checker::{Checker, CorrespondenceChecker};
pub use clouds::{Clouds, Estimate, Needs};
pub use colored::ColoredIcp;
pub use convergence::{Convergence, DeltaCriteria, IterationStats, StopReason};
pub use correspondence::{CorrespondenceParams, CorrespondenceSearch, Pair, associate};
pub use denoise::Denoised;
pub use error::Error;
pub use estimator::{Estimator, Kabsch};
pub use factor::Factor;
pub use feature_match::{BRUTE_FORCE_MAX_DATA, FeatureMatchParams, FeatureSearch, match_features};
pub use fgr::{FgrOutcome, FgrParams, fgr, fgr_correspondences};
pub use fpfh::{FPFH_DIM, Fpfh, FpfhParams, FpfhVariant, compute_fpfh};
pub use gicp::Gicp;
pub use global::{
    FeatureCloud, FeatureParams, GlobalMethod, GlobalParams, GlobalResult, evaluate,
    register_global,
};
pub use linear_system::{LinearSystem, reduce_ordered, sum_ordered};
pub use multi_scale::{Level, PrepareParams, Prepared, Pyramid, PyramidParams};
pub use point_to_plane::PointToPlane;
pub use point_to_point::PointToPoint;
pub use problem::IcpProblem;
pub use ransac::{RansacOutcome, RansacParams, ransac};
pub use registration::Registration;
pub use result::{DEGENERATE_RATIO, Degeneracy, RegistrationResult};
pub use robust_kernel::{Cauchy, GemanMcClure, Huber, L2, Robust, RobustKernel, Tukey};
pub use solver::{GaussNewton, LevenbergMarquardt, Problem, Solver};
pub use symmetric::{FrozenSymmetric, SymmetricPointToPlane};
pub use umeyama::umeyama;
pub use validate::{
    IDENTICAL_TOLERANCE_M, MIN_POINTS, check_cloud, check_init, check_inputs, init_from_matrix,
};
