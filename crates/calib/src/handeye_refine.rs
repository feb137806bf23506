//! Nonlinear refinement of `x` and `y` together: Levenberg-Marquardt over se(3) × se(3) with robust
//! (IRLS) weights per station.
//!
//! Residual of station i (6 values): the measured `eye_i` against the one the model predicts,
//! `ê_i = x⁻¹ hand_i⁻¹ y`: `r_i = [log(R_e R_êᵀ) / σ_R; (t_e − t_ê) / σ_t]`, in the camera frame, where
//! the target poses' noise lives. We work on stations rather than on the n(n−1)/2 motion pairs: pairs
//! share stations, so their errors are correlated and a pair cost over-weights some stations; with `y`
//! as a nuisance unknown the station cost is the maximum-likelihood estimate under that noise.
//! `σ_R` and `σ_t` (which put radians and metres on one scale) are estimated from the residuals
//! (median of their norms, re-estimated after each solve, `sigma_rounds` solves) unless given.
//! Perturbations are on the right: `x ← x exp(δ_x)`, `y ← y exp(δ_y)`; the Jacobian is by central
//! differences (12 columns, cheap at this size).

use crate::motion::Chain;
use cellscan_geom::{Iso3, Vec3, Vec6, se3_exp, so3_log};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// 12x12 matrices over `[δ_x; δ_y]`.
pub type Mat12 = SMatrix<f64, 12, 12>;

/// The median of the norm of a 3-D standard normal vector (of the χ distribution with 3 degrees of freedom).
const CHI3_MEDIAN: f64 = 1.538_172;

/// A robust kernel for the per-station weights, on the normalized residual norm `s = |r_i|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// Plain least squares, `w = 1`.
    L2,
    /// Huber: `w = 1` for `s ≤ c`, else `c / s`.
    Huber {
        /// Threshold on the normalized residual norm.
        c: f64,
    },
    /// Cauchy: `w = 1 / (1 + (s/c)²)`.
    Cauchy {
        /// Scale on the normalized residual norm.
        c: f64,
    },
}

impl Kernel {
    /// The IRLS weight `w(s) = ρ'(s)/s` of a normalized residual norm `s`.
    pub fn weight(&self, s: f64) -> f64 {
        match *self {
            Kernel::L2 => 1.0,
            Kernel::Huber { c } => {
                if s <= c {
                    1.0
                } else {
                    c / s
                }
            }
            Kernel::Cauchy { c } => 1.0 / (1.0 + (s / c) * (s / c)),
        }
    }
}

/// Parameters of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Robust kernel; default Huber with c = 3.5 (about the 95 % quantile of a 6-D normal's norm, so
    /// inliers keep weight 1).
    pub kernel: Kernel,
    /// Maximum LM iterations per round; default 50.
    pub max_iterations: u32,
    /// Noise of the target rotations, radians; `None` (default) estimates it from the residuals.
    pub rotation_sigma_rad: Option<f64>,
    /// Noise of the target translations, metres; `None` (default) estimates it from the residuals.
    pub translation_sigma_m: Option<f64>,
    /// Solves with estimated σ: the first from the start's residuals, each next one after
    /// re-estimating σ from the previous solve's (stopping early once σ moves less than 1 %); default 2.
    pub sigma_rounds: u32,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            kernel: Kernel::Huber { c: 3.5 },
            max_iterations: 50,
            rotation_sigma_rad: None,
            translation_sigma_m: None,
            sigma_rounds: 2,
        }
    }
}

/// The result of [`refine`].
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The refined `x`.
    pub x: Iso3,
    /// The refined `y`.
    pub y: Iso3,
    /// LM iterations over all rounds.
    pub iterations: u32,
    /// True when the last round stopped on a small step rather than the iteration limit.
    pub converged: bool,
    /// The robust cost `Σ w_i |r_i|²` at the start (with the final σ) ...
    pub initial_cost: f64,
    /// ... and at the end.
    pub final_cost: f64,
    /// The σ_R used, radians.
    pub rotation_sigma_rad: f64,
    /// The σ_t used, metres.
    pub translation_sigma_m: f64,
    /// Normalized residual norm `|r_i|` per station at the end.
    pub normalized_residuals: Vec<f64>,
    /// Robust weight per station at the end.
    pub weights: Vec<f64>,
    /// Covariance of `[δ_x; δ_y]` (right perturbations: rotation then translation, each in the frame of
    /// the transform's right side), `s² (JᵀWJ)⁻¹` with `s² = Σ w r² / (6n − 12)`; `None` if singular.
    pub covariance: Option<Mat12>,
}

/// Refines `x` and `y` of `hand_i * x * eye_i == y` from the starting values `x0`, `y0`.
pub fn refine(chain: &Chain, x0: Iso3, y0: Iso3, params: &RefineParams) -> Refined {
    let fixed = params.rotation_sigma_rad.zip(params.translation_sigma_m);
    let rounds = if fixed.is_some() {
        1
    } else {
        params.sigma_rounds.max(1)
    };
    let (mut x, mut y) = (x0, y0);
    let mut iterations = 0;
    let mut converged = false;
    let mut sigma = fixed.unwrap_or_else(|| estimate_sigmas(chain, &x, &y));
    for round in 0..rounds {
        if round > 0 {
            let next = estimate_sigmas(chain, &x, &y);
            let moved = |a: f64, b: f64| (a - b).abs() > 0.01 * b;
            if round > 1 && !moved(next.0, sigma.0) && !moved(next.1, sigma.1) {
                break;
            }
            sigma = next;
        }
        let (nx, ny, it, conv) = lm(chain, x, y, sigma, params);
        (x, y, converged) = (nx, ny, conv);
        iterations += it;
    }
    let initial_cost = cost(chain, &x0, &y0, sigma, &params.kernel);
    let final_cost = cost(chain, &x, &y, sigma, &params.kernel);
    let r = residuals(chain, &x, &y, sigma);
    let normalized_residuals: Vec<f64> = r.iter().map(|ri| ri.norm()).collect();
    let weights: Vec<f64> = normalized_residuals
        .iter()
        .map(|&s| params.kernel.weight(s))
        .collect();
    let (jtj, _) = normal_equations(chain, &x, &y, sigma, &weights);
    let dof = (6 * chain.len()).saturating_sub(12).max(1) as f64;
    let covariance = jtj.try_inverse().map(|inv| inv * (final_cost / dof));
    Refined {
        x,
        y,
        iterations,
        converged,
        initial_cost,
        final_cost,
        rotation_sigma_rad: sigma.0,
        translation_sigma_m: sigma.1,
        normalized_residuals,
        weights,
        covariance,
    }
}

/// The unnormalized residual of station i: rotation (rad) and translation (m) in the camera frame.
pub(crate) fn station_error(chain: &Chain, i: usize, x: &Iso3, y: &Iso3) -> (Vec3, Vec3) {
    let predicted = x.inverse() * chain.hand[i].inverse() * y;
    let e = &chain.eye[i];
    let r = so3_log(&(e.rotation * predicted.rotation.inverse()));
    (r, e.translation.vector - predicted.translation.vector)
}

/// σ_R and σ_t from the medians of the residual norms (floored at 1e-9 so exact data stays finite).
fn estimate_sigmas(chain: &Chain, x: &Iso3, y: &Iso3) -> (f64, f64) {
    let mut rot: Vec<f64> = Vec::with_capacity(chain.len());
    let mut tra: Vec<f64> = Vec::with_capacity(chain.len());
    for i in 0..chain.len() {
        let (r, t) = station_error(chain, i, x, y);
        rot.push(r.norm());
        tra.push(t.norm());
    }
    (
        (median(&mut rot) / CHI3_MEDIAN).max(1e-9),
        (median(&mut tra) / CHI3_MEDIAN).max(1e-9),
    )
}

pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn residuals(chain: &Chain, x: &Iso3, y: &Iso3, sigma: (f64, f64)) -> Vec<Vec6> {
    (0..chain.len())
        .map(|i| {
            let (r, t) = station_error(chain, i, x, y);
            let (r, t) = (r / sigma.0, t / sigma.1);
            Vec6::new(r.x, r.y, r.z, t.x, t.y, t.z)
        })
        .collect()
}

fn cost(chain: &Chain, x: &Iso3, y: &Iso3, sigma: (f64, f64), kernel: &Kernel) -> f64 {
    residuals(chain, x, y, sigma)
        .iter()
        .map(|r| kernel.weight(r.norm()) * r.norm_squared())
        .sum()
}

fn apply(x: &Iso3, y: &Iso3, delta: &SVector<f64, 12>) -> (Iso3, Iso3) {
    let dx = Vec6::from_iterator(delta.iter().take(6).copied());
    let dy = Vec6::from_iterator(delta.iter().skip(6).copied());
    (x * se3_exp(&dx), y * se3_exp(&dy))
}

/// `JᵀWJ` and `JᵀWr` at (x, y), J by central differences.
fn normal_equations(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    sigma: (f64, f64),
    weights: &[f64],
) -> (Mat12, SVector<f64, 12>) {
    const H: f64 = 1e-6;
    let n = chain.len();
    let r0 = residuals(chain, x, y, sigma);
    let mut jac = DMatrix::<f64>::zeros(6 * n, 12);
    for k in 0..12 {
        let mut d = SVector::<f64, 12>::zeros();
        d[k] = H;
        let (xp, yp) = apply(x, y, &d);
        let (xm, ym) = apply(x, y, &(-d));
        let rp = residuals(chain, &xp, &yp, sigma);
        let rm = residuals(chain, &xm, &ym, sigma);
        for i in 0..n {
            for c in 0..6 {
                jac[(6 * i + c, k)] = (rp[i][c] - rm[i][c]) / (2.0 * H);
            }
        }
    }
    let mut r = DVector::<f64>::zeros(6 * n);
    for i in 0..n {
        let sw = weights[i].sqrt();
        for c in 0..6 {
            r[6 * i + c] = r0[i][c] * sw;
            for k in 0..12 {
                jac[(6 * i + c, k)] *= sw;
            }
        }
    }
    let jtj = jac.transpose() * &jac;
    let jtr = jac.transpose() * r;
    (
        Mat12::from_fn(|i, j| jtj[(i, j)]),
        SVector::<f64, 12>::from_fn(|i, _| jtr[i]),
    )
}

/// One round of LM at fixed σ; returns (x, y, iterations, converged).
fn lm(
    chain: &Chain,
    mut x: Iso3,
    mut y: Iso3,
    sigma: (f64, f64),
    params: &RefineParams,
) -> (Iso3, Iso3, u32, bool) {
    let mut lambda = 1e-4;
    let mut current = cost(chain, &x, &y, sigma, &params.kernel);
    for it in 0..params.max_iterations {
        let weights: Vec<f64> = residuals(chain, &x, &y, sigma)
            .iter()
            .map(|r| params.kernel.weight(r.norm()))
            .collect();
        let (jtj, jtr) = normal_equations(chain, &x, &y, sigma, &weights);
        let mut accepted = false;
        for _ in 0..10 {
            let mut a = jtj;
            for k in 0..12 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(delta) = a.cholesky().map(|c| -c.solve(&jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let (nx, ny) = apply(&x, &y, &delta);
            let candidate = cost(chain, &nx, &ny, sigma, &params.kernel);
            if candidate.is_finite() && candidate <= current {
                (x, y) = (nx, ny);
                let gain = current - candidate;
                current = candidate;
                lambda = (lambda * 0.3).max(1e-12);
                accepted = true;
                if delta.norm() < 1e-10 || gain <= 1e-12 * current.max(1e-300) {
                    return (x, y, it + 1, true);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            // No step lowers the cost: a (local) minimum at this precision.
            return (x, y, it + 1, true);
        }
    }
    (x, y, params.max_iterations, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_weigh_as_documented() {
        assert_eq!(Kernel::L2.weight(10.0), 1.0);
        assert_eq!(Kernel::Huber { c: 2.0 }.weight(1.0), 1.0);
        assert_eq!(Kernel::Huber { c: 2.0 }.weight(4.0), 0.5);
        assert!((Kernel::Cauchy { c: 2.0 }.weight(2.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn median_of_odd_and_even_lengths() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
