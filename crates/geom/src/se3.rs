//! SO(3) and SE(3) exponential and logarithm maps, `hat`/`vee`, the left Jacobian, and pose differences.
//!
//! Twists are `Vec6 = [ω; v]`, rotation first (ω in radians, v in the unit of the translation).
//! `se3_exp(ξ) = [exp(ω^), J(ω) v; 0, 1]` with the left Jacobian `J` (Barfoot, "State Estimation for
//! Robotics", eq. 7.85-7.86); `so3_exp` is Rodrigues' formula in quaternion form
//! `q = [sin(θ/2) ω/θ, cos(θ/2)]`, θ = |ω|. Both maps switch to Taylor series near θ = 0, and `so3_log`
//! works from the quaternion (`θ = 2 atan2(|q_v|, |q_w|)`), which stays accurate at θ → π where the
//! matrix-trace formula `acos((tr R − 1)/2)` loses half of its digits.

use crate::types::{Iso3, Mat3, Quat, Vec3, Vec6};
use nalgebra::{Quaternion, Translation3};

/// Below this angle (radians) the exp/log maps use their Taylor series.
const SMALL_ANGLE_RAD: f64 = 1e-6;
/// Below this angle (radians) the left Jacobians use their Taylor series.
const SMALL_ANGLE_JACOBIAN_RAD: f64 = 1e-3;

/// The skew-symmetric matrix `ω^` with `ω^ x = ω × x`.
pub fn hat(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// The vector of a skew-symmetric matrix, the inverse of [`hat`] (uses the antisymmetric part).
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

/// The rotation `exp(ω^)` of the rotation vector `ω` (axis times angle in radians; Rodrigues).
pub fn so3_exp(w: &Vec3) -> Quat {
    let theta_sq = w.norm_squared();
    let theta = theta_sq.sqrt();
    let (imag_factor, real) = if theta < SMALL_ANGLE_RAD {
        // sin(θ/2)/θ = 1/2 − θ²/48 + …, cos(θ/2) = 1 − θ²/8 + …
        (0.5 - theta_sq / 48.0, 1.0 - theta_sq / 8.0)
    } else {
        let half = 0.5 * theta;
        (half.sin() / theta, half.cos())
    };
    let v = w * imag_factor;
    Quat::new_normalize(Quaternion::new(real, v.x, v.y, v.z))
}

/// The rotation vector `ω = log(q)` with |ω| ≤ π (axis times angle in radians).
///
/// At exactly π both `ω` and `−ω` are valid; the one of the quaternion's sign after making `w ≥ 0` is returned.
pub fn so3_log(q: &Quat) -> Vec3 {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let n = v.norm();
    // θ = 2 atan2(n, w); ω = θ v / n.
    let factor = if n < SMALL_ANGLE_RAD * 0.5 {
        // 2 atan(n/w)/n = (2/w)(1 − n²/(3w²) + …); here w ≈ 1.
        2.0 / w * (1.0 - n * n / (3.0 * w * w))
    } else {
        2.0 * n.atan2(w) / n
    };
    v * factor
}

/// The rotation angle of `q` in radians, in [0, π].
pub fn rotation_angle_rad(q: &Quat) -> f64 {
    2.0 * q.imag().norm().atan2(q.w.abs())
}

/// The left Jacobian of SO(3): `J(ω) = I + (1 − cos θ)/θ² ω^ + (θ − sin θ)/θ³ ω^²`.
pub fn so3_left_jacobian(w: &Vec3) -> Mat3 {
    let theta_sq = w.norm_squared();
    let theta = theta_sq.sqrt();
    let k = hat(w);
    let k2 = k * k;
    let (a, b) = if theta < SMALL_ANGLE_JACOBIAN_RAD {
        (0.5 - theta_sq / 24.0, 1.0 / 6.0 - theta_sq / 120.0)
    } else {
        // 1 − cos θ = 2 sin²(θ/2), without the cancellation.
        let s = (0.5 * theta).sin();
        (
            2.0 * s * s / theta_sq,
            (theta - theta.sin()) / (theta_sq * theta),
        )
    };
    Mat3::identity() + k * a + k2 * b
}

/// The inverse left Jacobian of SO(3): `J⁻¹(ω) = I − ω^/2 + (1 − (θ/2) cot(θ/2))/θ² ω^²` (finite up to θ < 2π).
pub fn so3_left_jacobian_inv(w: &Vec3) -> Mat3 {
    let theta_sq = w.norm_squared();
    let theta = theta_sq.sqrt();
    let k = hat(w);
    let k2 = k * k;
    let c = if theta < SMALL_ANGLE_JACOBIAN_RAD {
        1.0 / 12.0 + theta_sq / 720.0
    } else {
        let half = 0.5 * theta;
        (1.0 - half * half.cos() / half.sin()) / theta_sq
    };
    Mat3::identity() - k * 0.5 + k2 * c
}

/// The rigid transform `exp(ξ^)` of the twist `ξ = [ω; v]` (rotation first).
///
/// ```
/// use cellscan_geom::{Vec6, se3_exp, se3_log};
/// let xi = Vec6::new(0.0, 0.0, 0.5, 1.0, 0.0, 0.0); // 0.5 rad about z while moving along x
/// let a_from_b = se3_exp(&xi);
/// assert!((se3_log(&a_from_b) - xi).norm() < 1e-12);
/// ```
pub fn se3_exp(xi: &Vec6) -> Iso3 {
    let w = xi.fixed_rows::<3>(0).into_owned();
    let v = xi.fixed_rows::<3>(3).into_owned();
    let t = so3_left_jacobian(&w) * v;
    Iso3::from_parts(Translation3::from(t), so3_exp(&w))
}

/// The twist `ξ = [ω; v] = log(T)` with |ω| ≤ π, the inverse of [`se3_exp`].
pub fn se3_log(a_from_b: &Iso3) -> Vec6 {
    let w = so3_log(&a_from_b.rotation);
    let v = so3_left_jacobian_inv(&w) * a_from_b.translation.vector;
    Vec6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

/// The angle in radians (in [0, π]) of the rotation that takes `a` to `b`: the angle of `a⁻¹ b`.
pub fn rotation_angle(a: &Quat, b: &Quat) -> f64 {
    rotation_angle_rad(&(a.inverse() * b))
}

/// How far apart two transforms of the same pair of frames are, e.g. an estimate and its ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseDifference {
    /// Angle of `R_a⁻¹ R_b` in radians, in [0, π].
    pub rotation_rad: f64,
    /// Distance `|t_a − t_b|` between the translations, in the unit of the translations (metres inside).
    pub translation_m: f64,
}

/// The rotation and translation error between `estimate` and `truth` (both `a_from_b` of the same frames).
///
/// The rotation error is the angle of `R_est⁻¹ R_true`; the translation error is `|t_est − t_true|`,
/// the distance between where each puts the origin of frame b, measured in frame a.
///
/// ```
/// use cellscan_geom::{Iso3, Vec3, pose_difference};
/// let truth = Iso3::translation(1.0, 0.0, 0.0);
/// let estimate = Iso3::new(Vec3::new(1.0, 0.003, 0.0), Vec3::new(0.0, 0.0, 0.01));
/// let d = pose_difference(&estimate, &truth);
/// assert!((d.rotation_rad - 0.01).abs() < 1e-12 && (d.translation_m - 0.003).abs() < 1e-12);
/// ```
pub fn pose_difference(estimate: &Iso3, truth: &Iso3) -> PoseDifference {
    PoseDifference {
        rotation_rad: rotation_angle(&estimate.rotation, &truth.rotation),
        translation_m: (estimate.translation.vector - truth.translation.vector).norm(),
    }
}

/// The largest differences between the relative poses `i_from_j` of two sets of poses of the same
/// frames (`estimate[k]` and `truth[k]` are both `world_from_k`), over every pair `i < j`: rotation
/// and translation each at its own worst pair. It scores a multi-view registration against its
/// truth whatever world frame the estimate is anchored in. Zero for fewer than two poses; pairs
/// beyond the shorter slice are ignored.
///
/// ```
/// use cellscan_geom::{Iso3, worst_relative_difference};
/// let truth = [Iso3::identity(), Iso3::translation(1.0, 0.0, 0.0)];
/// // The same relative pose, seen from another world frame: no difference.
/// let moved = truth.map(|t| Iso3::translation(0.0, 5.0, 0.0) * t);
/// assert!(worst_relative_difference(&moved, &truth).translation_m < 1e-12);
/// ```
pub fn worst_relative_difference(estimate: &[Iso3], truth: &[Iso3]) -> PoseDifference {
    let n = estimate.len().min(truth.len());
    let mut worst = PoseDifference {
        rotation_rad: 0.0,
        translation_m: 0.0,
    };
    for i in 0..n {
        for j in i + 1..n {
            let d = pose_difference(
                &(estimate[i].inverse() * estimate[j]),
                &(truth[i].inverse() * truth[j]),
            );
            worst.rotation_rad = worst.rotation_rad.max(d.rotation_rad);
            worst.translation_m = worst.translation_m.max(d.translation_m);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn iso_close(a: &Iso3, b: &Iso3, eps: f64) -> bool {
        let d = pose_difference(a, b);
        d.rotation_rad < eps && d.translation_m < eps
    }

    fn unit_axis() -> impl Strategy<Value = Vec3> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("non-zero axis", |(x, y, z)| x * x + y * y + z * z > 1e-4)
            .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
    }

    fn twist(max_angle: f64) -> impl Strategy<Value = Vec6> {
        (
            unit_axis(),
            0.0..max_angle,
            -5.0..5.0f64,
            -5.0..5.0f64,
            -5.0..5.0f64,
        )
            .prop_map(|(axis, angle, x, y, z)| {
                let w = axis * angle;
                Vec6::new(w.x, w.y, w.z, x, y, z)
            })
    }

    #[test]
    fn hat_is_the_cross_product_and_vee_inverts_it() {
        let w = Vec3::new(0.3, -1.2, 2.5);
        let x = Vec3::new(-0.7, 0.4, 1.1);
        assert!((hat(&w) * x - w.cross(&x)).norm() < 1e-15);
        assert_eq!(vee(&hat(&w)), w);
    }

    #[test]
    fn so3_exp_matches_nalgebra_rodrigues() {
        let w = Vec3::new(0.4, -0.2, 1.3);
        let ours = so3_exp(&w);
        let theirs = Quat::from_scaled_axis(w);
        assert!(ours.angle_to(&theirs) < 1e-14);
        // A quarter turn about z takes x to y.
        let q = so3_exp(&Vec3::new(0.0, 0.0, PI / 2.0));
        assert!((q * Vec3::x() - Vec3::y()).norm() < 1e-15);
    }

    #[test]
    fn small_angles_use_accurate_series() {
        for &theta in &[0.0, 1e-300, 1e-12, 1e-8, 3e-7, 1e-6, 2e-6, 1e-4] {
            let w = Vec3::new(1.0, -2.0, 0.5).normalize() * theta;
            let back = so3_log(&so3_exp(&w));
            assert!((back - w).norm() <= 1e-14 * theta, "θ={theta}: {back:?}");
            // The Jacobians are continuous across their Taylor threshold.
            let j = so3_left_jacobian(&w) * so3_left_jacobian_inv(&w);
            assert!((j - Mat3::identity()).norm() < 1e-14);
        }
        for &theta in &[0.999e-3, 1.001e-3] {
            let w = Vec3::new(0.0, 0.6, 0.8) * theta;
            let j = so3_left_jacobian(&w) * so3_left_jacobian_inv(&w);
            assert!((j - Mat3::identity()).norm() < 1e-14);
        }
    }

    #[test]
    fn log_near_pi_keeps_the_angle_and_axis() {
        let axis = Vec3::new(1.0, 2.0, -2.0) / 3.0;
        for &delta in &[0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
            let w = axis * (PI - delta);
            let back = so3_log(&so3_exp(&w));
            assert!((back - w).norm() < 1e-12, "δ={delta}: {back:?}");
        }
        // Exactly π from a matrix: either sign of the axis is right, and exp(log) gives the matrix back.
        let r = crate::types::Rot3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), PI);
        let q = Quat::from_rotation_matrix(&r);
        let w = so3_log(&q);
        assert!((w.norm() - PI).abs() < 1e-12);
        assert!((w.normalize().dot(&axis).abs() - 1.0).abs() < 1e-12);
        assert!(so3_exp(&w).angle_to(&q) < 1e-12);
    }

    #[test]
    fn left_jacobian_matches_finite_differences() {
        // J(ω) δ ≈ log(exp(ω + δ) exp(ω)⁻¹) for small δ (left Jacobian definition).
        let w = Vec3::new(0.7, -0.3, 1.9);
        let j = so3_left_jacobian(&w);
        let h = 1e-6;
        for i in 0..3 {
            let mut d = Vec3::zeros();
            d[i] = h;
            let num = so3_log(&(so3_exp(&(w + d)) * so3_exp(&w).inverse())) / h;
            assert!((num - j.column(i)).norm() < 1e-5, "column {i}");
        }
    }

    #[test]
    fn pose_difference_reports_radians_and_metres() {
        let a = Iso3::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.0, 0.1));
        let b = Iso3::new(Vec3::new(1.0, 2.0, 3.5), Vec3::new(0.0, 0.0, 0.4));
        let d = pose_difference(&a, &b);
        assert!((d.rotation_rad - 0.3).abs() < 1e-14);
        assert!((d.translation_m - 0.5).abs() < 1e-14);
        assert!(
            (rotation_angle(&so3_exp(&Vec3::new(3.0, 0.0, 0.0)), &Quat::identity()) - 3.0).abs()
                < 1e-14
        );
    }

    proptest! {
        #[test]
        fn log_inverts_exp_below_pi(xi in twist(PI - 1e-6)) {
            let back = se3_log(&se3_exp(&xi));
            prop_assert!((back - xi).norm() < 1e-9 * (1.0 + xi.norm()), "{xi:?} -> {back:?}");
        }

        #[test]
        fn exp_inverts_log(xi in twist(3.0 * PI)) {
            // Any transform, including rotations past π (their log wraps into |ω| ≤ π).
            let t = se3_exp(&xi);
            let back = se3_exp(&se3_log(&t));
            prop_assert!(iso_close(&back, &t, 1e-9));
            prop_assert!(se3_log(&t).fixed_rows::<3>(0).norm() <= PI + 1e-12);
        }

        #[test]
        fn exp_of_rotation_only_twists_composes(axis in unit_axis(), a in -3.0..3.0f64, b in -3.0..3.0f64) {
            // Rotations about one axis commute: exp(aω) exp(bω) = exp((a+b)ω).
            let xa = Vec6::new(axis.x * a, axis.y * a, axis.z * a, 0.3 * a, -0.2 * a, 0.1 * a);
            let xb = Vec6::new(axis.x * b, axis.y * b, axis.z * b, 0.3 * b, -0.2 * b, 0.1 * b);
            let composed = se3_exp(&xa) * se3_exp(&xb);
            prop_assert!(iso_close(&composed, &se3_exp(&(xa + xb)), 1e-9));
        }

        #[test]
        fn composition_and_inverse_through_log(x1 in twist(3.0), x2 in twist(3.0)) {
            let t1 = se3_exp(&x1);
            let t2 = se3_exp(&x2);
            let t12 = t1 * t2;
            // exp(log(T1 T2)) = T1 T2, and log(T⁻¹) = −log(T) below π.
            prop_assert!(iso_close(&se3_exp(&se3_log(&t12)), &t12, 1e-9));
            prop_assert!((se3_log(&t1.inverse()) + x1).norm() < 1e-9 * (1.0 + x1.norm()));
            // The pose difference of T and T·exp(δ) is the size of δ's rotation.
            let d = pose_difference(&t12, &(t12 * se3_exp(&Vec6::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.0))));
            prop_assert!((d.rotation_rad - 0.01).abs() < 1e-12);
        }
    }

    #[test]
    fn the_worst_relative_difference_takes_each_part_at_its_own_worst_pair() {
        let truth = [
            Iso3::identity(),
            Iso3::translation(1.0, 0.0, 0.0),
            Iso3::translation(0.0, 1.0, 0.0),
        ];
        let mut estimate = truth;
        // View 1 slid 3 mm, view 2 turned 0.01 rad about its own origin.
        estimate[1] = Iso3::translation(1.003, 0.0, 0.0);
        estimate[2] = truth[2] * Iso3::rotation(Vec3::z() * 0.01);
        let d = worst_relative_difference(&estimate, &truth);
        assert!((d.rotation_rad - 0.01).abs() < 1e-12, "{d:?}");
        assert!(d.translation_m > 0.003 - 1e-12, "{d:?}");
        assert_eq!(
            worst_relative_difference(&truth[..1], &truth[..1]).rotation_rad,
            0.0
        );
    }
}
