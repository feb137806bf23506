//! Nonlinear refinement of `x` and `y` together: Levenberg-Marquardt over se(3) × se(3), the
//! maximum-likelihood estimate for noise on the measured target poses, made robust by rejecting
//! outlier stations first.
//!
//! Residual of station i (6 values): the measured `eye_i` against the one the model predicts,
//! `ê_i = x⁻¹ hand_i⁻¹ y`: `e_i = [log(R_e R_êᵀ); t_e − t_ê]`, in the camera frame, where the target
//! poses' noise lives (a rotation noise multiplied on the left of `camera_from_target`, a translation
//! noise added to it), normalized by the noise model ([`Noise`]: `r_i = W e_i`). We work on stations
//! rather than on the n(n−1)/2 motion pairs or on motions relative to one station: pairs share
//! stations, so their errors are correlated and a pair cost over-weights some stations (a reference
//! station's error enters every motion); with `y` as a nuisance unknown the station cost is the
//! likelihood of the measurements themselves.
//!
//! Two stages:
//! 1. Robust: an isotropic σ from the median residual norms of the start, the kernel's IRLS weights,
//!    `sigma_rounds` solves re-estimating σ. Stations whose score (the normalized residual
//!    studentized by the station's leverage, see `station_scores`) then exceeds `reject_score` are
//!    outliers (a flipped marker pose, a wrong robot pose) and get weight 0.
//! 2. Maximum likelihood on the remaining stations: plain least squares under a noise covariance
//!    fitted to their residuals (the model chosen by BIC unless given, see [`Noise`]), re-fitted after
//!    each solve (`ml_rounds` solves, stopping once no σ moves by 1 %): the fixed point of that
//!    alternation is the joint maximum-likelihood estimate of (x, y, Σ). The outlier test is then
//!    repeated under the final noise (once).
//!
//! Perturbations are on the right: `x ← x exp(δ_x)`, `y ← y exp(δ_y)`; the Jacobian is analytic.
//! Each noise fit is made at the (x, y) of the solve before it, and the solve after it uses that noise
//! (for the with-robot model also its per-station lever arms): the alternation's fixed point is the
//! joint estimate, and stopping one step early leaves a second-order difference.

use crate::handeye_lm::{
    cost, errors, lm, normal_equations, normalized_norms, robot_jacobians, station_scores,
};
use crate::handeye_noise::{Noise, NoiseModel, RobotJacobian};
use crate::motion::Chain;
use cellscan_geom::{Iso3, Mat3, Vec3, Vec6, so3_log};
use nalgebra::SMatrix;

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
    /// Robust kernel of the first stage; default Huber with c = 3.5 (about the 95 % quantile of a 6-D
    /// normal's norm, so inliers keep weight 1).
    pub kernel: Kernel,
    /// Maximum LM iterations per solve; default 50.
    pub max_iterations: u32,
    /// Noise of the target rotations, radians; `None` (default) estimates the noise from the residuals.
    pub rotation_sigma_rad: Option<f64>,
    /// Noise of the target translations, metres; `None` (default) estimates the noise from the residuals.
    pub translation_sigma_m: Option<f64>,
    /// Solves of the robust stage: the first with σ from the start's residuals, each next one after
    /// re-estimating σ from the previous solve's (stopping early once σ moves less than 1 %); default 2.
    pub sigma_rounds: u32,
    /// A station whose score (its studentized normalized residual) after the robust stage exceeds
    /// this is left out of the maximum-likelihood stage; default `Some(5.0)` (a 6-D standard normal's
    /// norm exceeds 5 with probability 3·10⁻⁴). `None` keeps every station.
    pub reject_score: Option<f64>,
    /// The noise covariance of the maximum-likelihood stage; `None` (default) picks it by BIC.
    pub noise_model: Option<NoiseModel>,
    /// Solves of the maximum-likelihood stage (each after re-fitting the noise); default 4; 0 stops
    /// after the robust stage.
    pub ml_rounds: u32,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            kernel: Kernel::Huber { c: 3.5 },
            max_iterations: 50,
            rotation_sigma_rad: None,
            translation_sigma_m: None,
            sigma_rounds: 2,
            reject_score: Some(5.0),
            noise_model: None,
            ml_rounds: 4,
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
    /// LM iterations over all solves.
    pub iterations: u32,
    /// True when the last solve stopped on a small step rather than the iteration limit.
    pub converged: bool,
    /// The cost `Σ w_i |r_i|²` at the start (with the final noise and weights) ...
    pub initial_cost: f64,
    /// ... and at the end.
    pub final_cost: f64,
    /// The final noise model and covariance of the target poses.
    pub noise: Noise,
    /// The noise's root-mean-square σ of the rotation components, radians.
    pub rotation_sigma_rad: f64,
    /// The noise's root-mean-square σ of the translation components, metres.
    pub translation_sigma_m: f64,
    /// Normalized residual norm `|r_i|` per station at the end.
    pub normalized_residuals: Vec<f64>,
    /// Weight per station at the end (0 for a rejected station; 1, or the kernel's, for the others).
    pub weights: Vec<f64>,
    /// Covariance of `[δ_x; δ_y]` (right perturbations: rotation then translation, each in the frame of
    /// the transform's right side), `s² (JᵀWJ)⁻¹` with `s² = Σ w r² / (6m − 12)` over the m kept
    /// stations; `None` if singular.
    pub covariance: Option<Mat12>,
}

impl Refined {
    /// The covariance of x's rotation (right frame, radians²) and of its translation (left frame,
    /// metres²), from [`Refined::covariance`]: with `x exp(δ)` the translation moves by `R δ_v` to first
    /// order. `None` if the covariance was singular.
    pub fn x_covariance(&self) -> Option<(Mat3, Mat3)> {
        let cov = self.covariance?;
        let r = self.x.rotation.to_rotation_matrix().into_inner();
        Some((
            cov.fixed_view::<3, 3>(0, 0).into_owned(),
            r * cov.fixed_view::<3, 3>(3, 3) * r.transpose(),
        ))
    }
}

/// Refines `x` and `y` of `hand_i * x * eye_i == y` from the starting values `x0`, `y0`.
pub fn refine(chain: &Chain, x0: Iso3, y0: Iso3, params: &RefineParams) -> Refined {
    let fixed = params
        .rotation_sigma_rad
        .zip(params.translation_sigma_m)
        .map(Noise::isotropic);
    let n = chain.len();
    let (mut x, mut y) = (x0, y0);
    let mut iterations = 0;
    let mut converged = false;
    let mut noise = fixed
        .clone()
        .unwrap_or_else(|| Noise::isotropic(estimate_sigmas(chain, &x, &y)));
    let robust = |s: f64| params.kernel.weight(s);
    let rounds = if fixed.is_some() {
        1
    } else {
        params.sigma_rounds.max(1)
    };
    for round in 0..rounds {
        if round > 0 {
            let next = Noise::isotropic(estimate_sigmas(chain, &x, &y));
            if round > 1 && next.moved_from(&noise) < 0.01 {
                break;
            }
            noise = next;
        }
        let w = |_: usize, s: f64| robust(s);
        let (nx, ny, it, conv) = lm(chain, x, y, &noise, params, &w);
        (x, y, converged) = (nx, ny, conv);
        iterations += it;
    }
    let mut weights: Vec<f64> = normalized_norms(chain, &x, &y, &noise)
        .iter()
        .map(|&s| robust(s))
        .collect();
    if params.ml_rounds > 0 {
        let everyone = vec![true; n];
        let estimated = fixed.is_none();
        let mut keep = kept(
            &station_scores(chain, &x, &y, &noise, &everyone, estimated),
            params.reject_score,
        );
        for pass in 0..2 {
            for round in 0..params.ml_rounds {
                if fixed.is_none() {
                    // Lever arms only where the with-robot model may be fitted.
                    let robot = match params.noise_model {
                        None | Some(NoiseModel::WithRobot) => robot_jacobians(chain, &x, &y),
                        Some(_) => Vec::new(),
                    };
                    let e: Vec<Vec6> = errors(chain, &x, &y)
                        .into_iter()
                        .zip(&keep)
                        .filter_map(|(e, &k)| k.then_some(e))
                        .collect();
                    let kept_robot: Vec<RobotJacobian> = robot
                        .iter()
                        .zip(&keep)
                        .filter_map(|(h, &k)| k.then_some(*h))
                        .collect();
                    let fitted = match params.noise_model {
                        Some(model) => Noise::fit(model, &e, &kept_robot),
                        None => Noise::select(&e, &kept_robot),
                    };
                    if let Some(next) = fitted.map(|n| n.for_stations(&robot)) {
                        let moved = next.moved_from(&noise);
                        noise = next;
                        if round > 0 && moved < 0.01 {
                            break;
                        }
                    }
                }
                let w = |i: usize, _: f64| if keep[i] { 1.0 } else { 0.0 };
                let (nx, ny, it, conv) = lm(chain, x, y, &noise, params, &w);
                (x, y, converged) = (nx, ny, conv);
                iterations += it;
            }
            let again = kept(
                &station_scores(chain, &x, &y, &noise, &keep, estimated),
                params.reject_score,
            );
            if again == keep || pass == 1 {
                break;
            }
            keep = again;
        }
        weights = keep.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect();
    }
    let initial_cost = cost(chain, &x0, &y0, &noise, &weights);
    let final_cost = cost(chain, &x, &y, &noise, &weights);
    let normalized_residuals = normalized_norms(chain, &x, &y, &noise);
    let (jtj, _) = normal_equations(chain, &x, &y, &noise, &weights);
    let m = weights.iter().filter(|&&w| w > 0.0).count().min(n);
    let dof = (6 * m).saturating_sub(12).max(1) as f64;
    let covariance = jtj.try_inverse().map(|inv| inv * (final_cost / dof));
    Refined {
        x,
        y,
        iterations,
        converged,
        initial_cost,
        final_cost,
        rotation_sigma_rad: noise.rotation_sigma_rad(),
        translation_sigma_m: noise.translation_sigma_m(),
        noise,
        normalized_residuals,
        weights,
        covariance,
    }
}

/// Which stations pass the outlier test (all when there is no threshold, or when fewer than 3 would).
fn kept(norms: &[f64], reject_score: Option<f64>) -> Vec<bool> {
    let keep: Vec<bool> = norms
        .iter()
        .map(|&s| reject_score.is_none_or(|c| s <= c))
        .collect();
    if keep.iter().filter(|&&k| k).count() < 3 {
        vec![true; norms.len()]
    } else {
        keep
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
