//! Symmetric point-to-plane ICP (Rusinkiewicz, "A symmetric objective function for ICP", SIGGRAPH 2019).
//!
//! `r = (T p − y)ᵀ (n_y + R n_p)`, `error = ½ r²`: the residual vanishes when the two points lie on a
//! common quadric through both normals, which widens the basin of point-to-plane on curved surfaces.
//! The Jacobian includes the rotation of the source normal (eq. 7 of the paper linearised exactly):
//! with `m = n_y + R n_p`, `a = Rᵀ m`, `e = Rᵀ (T p − y)`:
//! `∂r/∂ω = p × a + n_p × e`, `∂r/∂v = a`.
//!
//! Normal orientation does not matter: when `n_yᵀ R n_p < 0` the source normal is flipped for that
//! pair, so clouds whose normals were oriented towards different viewpoints still add up.

use crate::clouds::{Clouds, Estimate, NORMALS, Needs};
use crate::factor::points;
use crate::{Factor, LinearSystem, Pair};
use cellscan_geom::{Mat3, Vec3, Vec6};

/// `n_p`, flipped when it points away from `n_y` once rotated into the target frame.
#[inline]
fn oriented(np: Vec3, ny: &Vec3, est: &Estimate) -> Vec3 {
    if (est.rotation * np).dot(ny) < 0.0 {
        -np
    } else {
        np
    }
}

/// The symmetric point-to-plane distance (normals on both clouds).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SymmetricPointToPlane;

impl Factor for SymmetricPointToPlane {
    const NEEDS: Needs = Needs {
        target: NORMALS,
        source: NORMALS,
    };

    #[inline]
    fn linearize(&self, clouds: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<LinearSystem> {
        let (p, y) = points(clouds, pair);
        let ny = clouds.target_normals[pair.target as usize].cast::<f64>();
        let np = oriented(
            clouds.source_normals[pair.source as usize].cast::<f64>(),
            &ny,
            est,
        );
        let d = est.target_from_source * p - y;
        let m = ny + est.rotation * np;
        let r = d.dot(&m);
        let a = est.rotation.tr_mul(&m);
        let e = est.rotation.tr_mul(&d);
        let jw = p.coords.cross(&a) + np.cross(&e);
        let j = Vec6::new(jw.x, jw.y, jw.z, a.x, a.y, a.z);
        Some(LinearSystem::from_scalar(&j, r, 1.0))
    }

    #[inline]
    fn error(&self, clouds: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<f64> {
        let (p, y) = points(clouds, pair);
        let ny = clouds.target_normals[pair.target as usize].cast::<f64>();
        let np = oriented(
            clouds.source_normals[pair.source as usize].cast::<f64>(),
            &ny,
            est,
        );
        let r = (est.target_from_source * p - y).dot(&(ny + est.rotation * np));
        Some(0.5 * r * r)
    }
}

/// Symmetric point-to-plane with the source normal frozen per iteration: `m = n_y + R_k n_p`, `R_k`
/// the rotation at the last association ([`Factor::update`]), held fixed within the step (as GICP
/// holds its `M`): `r = (T p − y)ᵀ m`, `∂r/∂ω = p × Rᵀ m`, `∂r/∂v = Rᵀ m`.
///
/// Its fixed point solves `Σ r ∂r/∂δ = 0` with the normals as data, not as unknowns: the exact
/// derivative of [`SymmetricPointToPlane`] also turns the noisy source normals to shrink the
/// residuals, which biases the rotation (cellscan ICP's finest level uses this one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrozenSymmetric {
    /// `R_k`, the rotation of the estimate the source normals are frozen at.
    pub rotation: Mat3,
}

impl Default for FrozenSymmetric {
    fn default() -> Self {
        Self {
            rotation: Mat3::identity(),
        }
    }
}

impl FrozenSymmetric {
    /// `m = n_y + R_k n_p` (the source normal flipped to agree with `n_y`).
    #[inline]
    fn normal_sum(&self, clouds: &Clouds<'_>, pair: &Pair) -> Vec3 {
        let ny = clouds.target_normals[pair.target as usize].cast::<f64>();
        let np = self.rotation * clouds.source_normals[pair.source as usize].cast::<f64>();
        if np.dot(&ny) < 0.0 { ny - np } else { ny + np }
    }
}

impl Factor for FrozenSymmetric {
    const NEEDS: Needs = Needs {
        target: NORMALS,
        source: NORMALS,
    };

    #[inline]
    fn linearize(&self, clouds: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<LinearSystem> {
        let (p, y) = points(clouds, pair);
        let m = self.normal_sum(clouds, pair);
        let r = (est.target_from_source * p - y).dot(&m);
        let a = est.rotation.tr_mul(&m);
        let pa = p.coords.cross(&a);
        let j = Vec6::new(pa.x, pa.y, pa.z, a.x, a.y, a.z);
        Some(LinearSystem::from_scalar(&j, r, 1.0))
    }

    #[inline]
    fn error(&self, clouds: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<f64> {
        let (p, y) = points(clouds, pair);
        let r = (est.target_from_source * p - y).dot(&self.normal_sum(clouds, pair));
        Some(0.5 * r * r)
    }

    fn update(&mut self, _clouds: &Clouds<'_>, _pairs: &[Pair], est: &Estimate) {
        self.rotation = est.rotation;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::factor::testing::{check_derivatives, snapped};
    use cellscan_cloud::PointCloud;
    use cellscan_geom::{Point3f, Vec3f, se3_exp};

    #[test]
    fn jacobian_matches_finite_differences() {
        let t = se3_exp(&Vec6::new(0.3, -0.2, 0.5, 0.1, 0.2, -0.3));
        let mut source = PointCloud::from_positions(vec![Point3f::new(0.4, -0.3, 1.2)]);
        source.normals = Some(vec![Vec3f::new(-0.2, 0.4, 0.9).normalize()]);
        let mut target = PointCloud::from_positions(vec![Point3f::new(0.1, 0.5, 0.7)]);
        target.normals = Some(vec![Vec3f::new(0.3, -0.5, 0.8).normalize()]);
        let pair = Pair {
            source: 0,
            target: 0,
            dist_sq: 0.0,
        };
        check_derivatives(&SymmetricPointToPlane, &target, &source, &pair, &t, false);
        let t = snapped(&t, &source.positions[0], &target.positions[0]);
        check_derivatives(&SymmetricPointToPlane, &target, &source, &pair, &t, true);
    }

    #[test]
    fn frozen_jacobian_matches_finite_differences_and_freezes_the_normal() {
        let t = se3_exp(&Vec6::new(0.3, -0.2, 0.5, 0.1, 0.2, -0.3));
        let mut source = PointCloud::from_positions(vec![Point3f::new(0.4, -0.3, 1.2)]);
        source.normals = Some(vec![Vec3f::new(-0.2, 0.4, 0.9).normalize()]);
        let mut target = PointCloud::from_positions(vec![Point3f::new(0.1, 0.5, 0.7)]);
        target.normals = Some(vec![Vec3f::new(0.3, -0.5, 0.8).normalize()]);
        let pair = Pair {
            source: 0,
            target: 0,
            dist_sq: 0.0,
        };
        let clouds = Clouds::new(&target, &source);
        let mut f = FrozenSymmetric::default();
        f.update(&clouds, &[pair], &Estimate::new(t));
        check_derivatives(&f, &target, &source, &pair, &t, false);
        let ts = snapped(&t, &source.positions[0], &target.positions[0]);
        check_derivatives(&f, &target, &source, &pair, &ts, true);
        // Frozen at the estimate, its residual is the symmetric one; its rotation gradient is not.
        let est = Estimate::new(t);
        let (a, b) = (
            f.linearize(&clouds, &pair, &est).unwrap(),
            SymmetricPointToPlane
                .linearize(&clouds, &pair, &est)
                .unwrap(),
        );
        assert!((a.error - b.error).abs() < 1e-12 * (1.0 + b.error));
        assert!((a.b - b.b).norm() > 1e-6, "{} vs {}", a.b, b.b);
    }
}
