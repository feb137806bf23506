//! Anderson acceleration of the ICP iteration (Walker and Ni 2011; on ICP: Pavlov, Ovchinnikov,
//! Derbyshev, Tsetserukou and Oseledets, "AA-ICP", ICRA 2018; Zhang, Yao and Deng, "Fast and
//! Robust Iterative Closest Point", TPAMI 2021).
//!
//! ICP is a fixed-point iteration `x ← G(x)`: associate at `x`, then solve. Near a minimum it
//! converges only linearly, slowest along the directions the surfaces barely constrain (a panel
//! sliding along itself): every step goes the same way and is a constant fraction of the last. Anderson
//! acceleration takes the next point as the combination of the last `m` images `G(x_i)` whose
//! residuals `f_i = G(x_i) − x_i` cancel best (a small least-squares problem), which extrapolates such
//! a geometric sequence to its limit. The pose is a twist `x = log(init⁻¹ · T)` with the rotation scaled
//! by the source's radius, so that both parts weigh as lengths.
//!
//! Safeguard: when the residual grows (the extrapolation overshot, or the correspondences changed
//! enough to change the map), the history is dropped and the iteration goes on from there with plain
//! steps until a new history builds up. The second time, acceleration stops for the rest of the run:
//! near the minimum the map is piecewise constant (each step changes a few correspondences), and
//! extrapolating it keeps the pose cycling where plain steps settle.

use cellscan_geom::{Iso3, Vec6, se3_exp, se3_log};
use nalgebra::{DMatrix, DVector};

/// The last iterates of one run and their images.
pub(crate) struct Anderson {
    depth: usize,
    /// Rotation scale, metres per radian (the source's RMS radius).
    scale: f64,
    init: Iso3,
    xs: Vec<Vec6>,
    gs: Vec<Vec6>,
    resets: u32,
}

/// Resets after which acceleration stops.
const MAX_RESETS: u32 = 2;

impl Anderson {
    /// Acceleration over the last `depth` steps of a run started at `init`, for a source of RMS
    /// radius `scale_m`.
    pub(crate) fn new(depth: usize, init: Iso3, scale_m: f64) -> Self {
        Self {
            depth,
            scale: scale_m.max(1e-9),
            init,
            xs: Vec::with_capacity(depth + 1),
            gs: Vec::with_capacity(depth + 1),
            resets: 0,
        }
    }

    /// Whether acceleration has stopped for this run (every later step is the plain one).
    pub(crate) fn is_over(&self) -> bool {
        self.resets >= MAX_RESETS
    }

    /// Drops the history (a step that is not one of the converging map, e.g. cut to a trust region).
    pub(crate) fn restart(&mut self) {
        self.xs.clear();
        self.gs.clear();
    }

    /// The next pose after `current`, whose plain ICP update is `plain`.
    pub(crate) fn next(&mut self, current: &Iso3, plain: &Iso3) -> Iso3 {
        if self.resets >= MAX_RESETS {
            return *plain;
        }
        let (x, g) = (self.coords(current), self.coords(plain));
        let f = g - x;
        if let (Some(x0), Some(g0)) = (self.xs.last(), self.gs.last())
            && f.norm() > (g0 - x0).norm()
        {
            self.xs.clear();
            self.gs.clear();
            self.resets += 1;
            if self.resets >= MAX_RESETS {
                return *plain;
            }
        }
        if self.xs.len() > self.depth {
            self.xs.remove(0);
            self.gs.remove(0);
        }
        self.xs.push(x);
        self.gs.push(g);
        let m = self.xs.len() - 1;
        if m == 0 {
            return *plain;
        }
        // ΔF and ΔG: differences of consecutive residuals and images.
        let mut df = DMatrix::<f64>::zeros(6, m);
        let mut dg = DMatrix::<f64>::zeros(6, m);
        for i in 0..m {
            let (fa, fb) = (self.gs[i] - self.xs[i], self.gs[i + 1] - self.xs[i + 1]);
            df.set_column(i, &(fb - fa));
            dg.set_column(i, &(self.gs[i + 1] - self.gs[i]));
        }
        // γ = argmin |f − ΔF γ|, with a tiny ridge for nearly parallel columns.
        let mut a = df.transpose() * &df;
        let ridge = 1e-10 * a.trace().max(1e-300);
        for i in 0..m {
            a[(i, i)] += ridge;
        }
        let rhs = df.transpose() * DVector::from_column_slice(f.as_slice());
        let Some(gamma) = a.cholesky().map(|c| c.solve(&rhs)) else {
            return *plain;
        };
        let step = &dg * gamma;
        let next = g - Vec6::from_column_slice(step.as_slice());
        if next.iter().all(|v| v.is_finite()) {
            self.pose(&next)
        } else {
            *plain
        }
    }

    fn coords(&self, t: &Iso3) -> Vec6 {
        let mut x = se3_log(&(self.init.inverse() * t));
        for i in 0..3 {
            x[i] *= self.scale;
        }
        x
    }

    fn pose(&self, x: &Vec6) -> Iso3 {
        let mut xi = *x;
        for i in 0..3 {
            xi[i] /= self.scale;
        }
        self.init * se3_exp(&xi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cellscan_geom::pose_difference;

    /// A linearly converging map (a contraction toward `limit` at rate 0.9 in pose coordinates):
    /// plain iteration needs ~130 steps to 1e-6; accelerated, a handful.
    #[test]
    fn extrapolates_a_linearly_converging_iteration() {
        let limit = se3_exp(&Vec6::new(0.02, -0.01, 0.03, 0.004, 0.002, -0.003));
        let init = Iso3::identity();
        let map = |t: &Iso3| -> Iso3 {
            let x = se3_log(&(limit.inverse() * t));
            limit * se3_exp(&(x * 0.9))
        };
        let (mut plain, mut fast) = (init, init);
        let mut acc = Anderson::new(5, init, 0.1);
        let mut fast_steps = None;
        for k in 0..200 {
            plain = map(&plain);
            fast = acc.next(&fast, &map(&fast));
            if fast_steps.is_none() && pose_difference(&fast, &limit).rotation_rad < 1e-9 {
                fast_steps = Some(k);
            }
        }
        assert!(pose_difference(&plain, &limit).rotation_rad < 1e-6);
        let k = fast_steps.expect("accelerated run reaches the limit");
        assert!(k < 20, "{k} steps");
    }

    #[test]
    fn a_growing_residual_drops_the_history() {
        let init = Iso3::identity();
        let mut acc = Anderson::new(3, init, 1.0);
        let step = |a: f64| se3_exp(&Vec6::new(0.0, 0.0, 0.0, a, 0.0, 0.0));
        acc.next(&init, &step(0.1));
        acc.next(&step(0.1), &step(0.15));
        assert_eq!(acc.xs.len(), 2);
        // A residual of 0.3 after one of 0.05: overshoot, history restarts from this point.
        let out = acc.next(&step(0.15), &step(0.45));
        assert_eq!(acc.xs.len(), 1);
        assert!(pose_difference(&out, &step(0.45)).translation_m < 1e-12);
        // Growth again: acceleration is over, every later step is the plain one.
        acc.next(&step(0.45), &step(1.0));
        acc.next(&step(1.0), &step(1.1));
        let out = acc.next(&step(1.1), &step(1.15));
        assert!(acc.xs.len() <= 1 && pose_difference(&out, &step(1.15)).translation_m < 1e-12);
    }
}
