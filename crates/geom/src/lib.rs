//! Geometry shared by every cellscan crate.
//!
//! Transforms are `f64` (`Iso3`) and named `a_from_b`, read right to left:
//! `base_from_camera = base_from_flange * flange_from_camera`. Lengths are metres, angles radians.
//! Twists are `[ω; v]`, rotation first. Robot vendors' angle conventions (DOBOT, KUKA, ABB, UR) and pose
//! files are converted here, at the boundary, so nothing past it sees degrees or millimetres.

mod error;
mod euler;
mod matrix;
mod pose_file;
mod rotation;
mod se3;
mod types;
mod units;
mod vendor;

pub use error::PoseError;
pub use euler::EulerConvention;
pub use matrix::{BOTTOM_ROW_TOLERANCE, ORTHONORMAL_TOLERANCE, format_pose_text, iso_from_matrix};
pub use pose_file::{
    PoseFile, QUATERNION_NORM_TOLERANCE, format_pose_json, format_pose_xyzrpy_json, parse_pose,
};
pub use rotation::{
    quat_from_axis_angle, quat_from_rotvec, quat_from_wxyz, quat_from_xyzw, quat_to_axis_angle,
    quat_to_rotvec, quat_to_wxyz, quat_to_xyzw,
};
pub use se3::{
    PoseDifference, hat, pose_difference, rotation_angle, rotation_angle_rad, se3_exp, se3_log,
    so3_exp, so3_left_jacobian, so3_left_jacobian_inv, so3_log, vee, worst_relative_difference,
};
pub use types::{Iso3, Mat3, Mat4, Mat6, Point3, Point3f, Quat, Rot3, Vec3, Vec3f, Vec6};
pub use units::{LengthUnit, ParseLengthError, format_length, parse_length};
pub use vendor::RobotConvention;
