//! Calibration for cellscan: hand-eye calibration (AX = XB and AX = YB).
//!
//! Stations ([`Station`]: `base_from_flange` and `camera_from_target`) are put in one canonical form,
//! `hand_i * x * eye_i == y` ([`Chain`]), for both mounts, so that every solver is written once. The
//! answers are named by their frames ([`EyeInHand`] `flange_from_camera`, [`EyeToHand`]
//! `base_from_camera`), so an inverted transform cannot be passed by accident.
//!
//! Frame directions: `a_from_b` maps coordinates in frame b to frame a (`base_from_flange` is the
//! flange's pose in the base frame, what a robot controller reports; `camera_from_target` is the
//! target's pose in the camera frame, what a marker or board detector reports). handeye_calib_camodocal's
//! `TransformPairsInput.yml` ([`parse_camodocal_stations`]) holds `T1_i = base_from_flange`
//! (`lookupTransform(base_link, ee_link)`) and `T2_i = camera_from_target` (`lookupTransform(camera,
//! ar_marker)`); its example is eye-to-hand (marker on the arm tip), and its `CalibratedTransform.yml`
//! is our `flange_from_target`.
//!
//! The refinement ([`refine`]) is the maximum-likelihood estimate for Gaussian noise on the measured
//! target poses (rotation noise multiplied on the left of `camera_from_target`, translation noise added,
//! covariance fitted to the data, [`Noise`]), optionally plus an orientation error of the robot's flange
//! that reaches each station through its lever arm ([`NoiseModel::WithRobot`]), after rejecting outlier
//! stations by their studentized residuals.

mod andreff;
mod cad;
mod daniilidis;
mod error;
mod handeye;
mod handeye_degeneracy;
mod handeye_linalg;
mod handeye_lm;
mod handeye_method;
mod handeye_noise;
mod handeye_quality;
mod handeye_refine;
mod handeye_scans;
mod handeye_warning;
mod horaud;
mod motion;
mod opencv_pairs;
mod opencv_yaml;
mod park_martin;
mod rng;
mod scan_refine;
mod shah;
mod station;
mod stations_file;
mod tsai_lenz;

pub use andreff::andreff;
pub use cad::*;
pub use daniilidis::daniilidis;
pub use error::CalibError;
pub use handeye::{HandEyeParams, HandEyeReport, Solution, calibrate};
pub use handeye_degeneracy::{DegeneracyParams, check_motions, motion_spread};
pub use handeye_method::Method;
pub use handeye_noise::{Noise, NoiseModel, RobotJacobian};
pub use handeye_quality::{PairResidual, Spread, StationResidual, Uncertainty};
pub use handeye_refine::{Kernel, Mat12, RefineParams, Refined, refine};
pub use handeye_scans::{ScanParams, ScanReport, calibrate_from_scans, load_scans};
pub use handeye_warning::Warning;
pub use horaud::horaud;
pub use motion::{Chain, Motion};
pub use opencv_pairs::{parse_camodocal_stations, parse_transform_pairs};
pub use opencv_yaml::{FsEntry, FsNode, parse_opencv_yaml};
pub use park_martin::park_martin;
pub use scan_refine::{JointParams, JointResult, ScanPairFit, refine_from_scans};
pub use shah::shah;
pub use station::{EyeInHand, EyeToHand, HandEye, Mount, Station};
pub use stations_file::{StationSet, parse_stations};
pub use tsai_lenz::tsai_lenz;
