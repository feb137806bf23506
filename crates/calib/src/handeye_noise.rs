//! The noise of the target poses, as the refinement models it: a zero-mean Gaussian on each station's
//! residual `e_i = [log(R_meas R_predᵀ); t_meas − t_pred]` (rotation in radians, translation in metres,
//! both in the camera frame: a left perturbation of `camera_from_target`), with a covariance `Σ` that is
//! estimated from the residuals.
//!
//! Three models of `Σ`, by their number of free parameters k: [`NoiseModel::Isotropic`] (one σ for the
//! rotation, one for the translation, k = 2), [`NoiseModel::PerAxis`] (one σ per camera axis and
//! component, k = 6) and [`NoiseModel::Full`] (any 6x6 covariance, k = 21). Each one's maximum-likelihood
//! fit to m residuals is a projection of their scatter matrix `S = Σ e eᵀ / m`; the refinement picks the
//! one with the lowest Bayesian information criterion `BIC = m log det Σ + Σ eᵀ Σ⁻¹ e + k log(6m)` unless
//! a model is given, so that an isotropic noise (as in the OpenCV benchmark) keeps the 2-parameter model
//! and a marker whose depth or in-plane axes are worse measured gets weights per axis.

use cellscan_geom::{Mat6, Vec6};

/// The smallest standard deviation a fit may give (so that exact data stay finite).
const FLOOR: f64 = 1e-9;

/// Which covariance the refinement fits to the target-pose residuals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseModel {
    /// One σ for the three rotation components, one for the three translation components.
    Isotropic,
    /// One σ per component (three rotation, three translation; camera axes).
    PerAxis,
    /// A full 6x6 covariance (correlations between axes and between rotation and translation).
    Full,
}

impl NoiseModel {
    /// Free parameters of the model.
    pub fn parameters(self) -> usize {
        match self {
            NoiseModel::Isotropic => 2,
            NoiseModel::PerAxis => 6,
            NoiseModel::Full => 21,
        }
    }

    /// The model's name, as reports print it.
    pub fn name(self) -> &'static str {
        match self {
            NoiseModel::Isotropic => "isotropic",
            NoiseModel::PerAxis => "per-axis",
            NoiseModel::Full => "full",
        }
    }
}

/// A fitted noise: the model and its covariance of `[rotation (rad); translation (m)]`, camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// The model the covariance was fitted with.
    pub model: NoiseModel,
    /// The covariance.
    pub covariance: Mat6,
    /// `W` with `Wᵀ W = Σ⁻¹`: `W e` is the normalized (whitened) residual.
    whiten: Mat6,
}

impl Noise {
    /// The isotropic noise of standard deviations `sigma = (rotation rad, translation m)` per component.
    pub fn isotropic(sigma: (f64, f64)) -> Noise {
        let (r, t) = (sigma.0.max(FLOOR), sigma.1.max(FLOOR));
        let d = Vec6::new(r, r, r, t, t, t);
        Noise {
            model: NoiseModel::Isotropic,
            covariance: Mat6::from_diagonal(&d.component_mul(&d)),
            whiten: Mat6::from_diagonal(&d.map(|v| 1.0 / v)),
        }
    }

    /// The maximum-likelihood fit of `model` to the residuals `e`; `None` for fewer residuals than
    /// the model needs (a full covariance from fewer than 12 stations is not trusted) or a singular fit.
    pub fn fit(model: NoiseModel, e: &[Vec6]) -> Option<Noise> {
        let m = e.len();
        let needed = match model {
            NoiseModel::Isotropic | NoiseModel::PerAxis => 2,
            NoiseModel::Full => 12,
        };
        if m < needed {
            return None;
        }
        let s: Mat6 = e.iter().map(|v| v * v.transpose()).sum::<Mat6>() / m as f64;
        let floor2 = FLOOR * FLOOR;
        let covariance = match model {
            NoiseModel::Isotropic => {
                let r = (s[(0, 0)] + s[(1, 1)] + s[(2, 2)]) / 3.0;
                let t = (s[(3, 3)] + s[(4, 4)] + s[(5, 5)]) / 3.0;
                return Some(Noise::isotropic((r.sqrt(), t.sqrt())));
            }
            NoiseModel::PerAxis => Mat6::from_diagonal(&s.diagonal().map(|v| v.max(floor2))),
            NoiseModel::Full => s + Mat6::identity() * floor2,
        };
        let l = covariance.cholesky()?.l();
        let whiten = l.try_inverse()?;
        Some(Noise {
            model,
            covariance,
            whiten,
        })
    }

    /// The fit of every model to `e`, the one with the lowest BIC.
    pub fn select(e: &[Vec6]) -> Option<Noise> {
        [NoiseModel::Isotropic, NoiseModel::PerAxis, NoiseModel::Full]
            .into_iter()
            .filter_map(|model| Noise::fit(model, e))
            .map(|n| (n.bic(e), n))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, n)| n)
    }

    /// The Bayesian information criterion of this noise on the residuals `e` (lower is better).
    pub fn bic(&self, e: &[Vec6]) -> f64 {
        let m = e.len() as f64;
        let log_det = 2.0 * (0..6).map(|k| self.whiten[(k, k)].abs().ln()).sum::<f64>();
        let fit: f64 = e.iter().map(|v| self.normalize(v).norm_squared()).sum();
        -m * log_det + fit + self.model.parameters() as f64 * (6.0 * m).ln()
    }

    /// `W`, with `Wᵀ W = Σ⁻¹`.
    pub(crate) fn whitening(&self) -> &Mat6 {
        &self.whiten
    }

    /// The normalized residual `W e` (a 6-D standard normal under this noise).
    pub fn normalize(&self, e: &Vec6) -> Vec6 {
        self.whiten * e
    }

    /// The root-mean-square standard deviation of the rotation components, radians.
    pub fn rotation_sigma_rad(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(0, 0).trace() / 3.0).sqrt()
    }

    /// The root-mean-square standard deviation of the translation components, metres.
    pub fn translation_sigma_m(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(3, 3).trace() / 3.0).sqrt()
    }

    /// How far the covariance moved from `other`'s: the largest relative change of a standard deviation.
    pub(crate) fn moved_from(&self, other: &Noise) -> f64 {
        (0..6)
            .map(|k| {
                let (a, b) = (
                    self.covariance[(k, k)].sqrt(),
                    other.covariance[(k, k)].sqrt(),
                );
                (a - b).abs() / b.max(FLOOR)
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn samples(m: usize, sd: [f64; 6], seed: u64) -> Vec<Vec6> {
        let mut rng = Rng::new(seed);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        // Box-Muller.
        let mut normal = || {
            let u = uniform().max(1e-300);
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos()
        };
        (0..m)
            .map(|_| Vec6::from_fn(|k, _| sd[k] * normal()))
            .collect()
    }

    #[test]
    fn isotropic_noise_keeps_the_isotropic_model() {
        let e = samples(15, [1e-3, 1e-3, 1e-3, 5e-4, 5e-4, 5e-4], 1);
        let n = Noise::select(&e).unwrap();
        assert_eq!(n.model, NoiseModel::Isotropic);
        assert!((n.rotation_sigma_rad() / 1e-3 - 1.0).abs() < 0.3);
    }

    #[test]
    fn a_worse_axis_gets_its_own_sigma() {
        let e = samples(40, [1e-3, 1e-3, 1e-3, 5e-4, 5e-4, 5e-3], 2);
        let n = Noise::select(&e).unwrap();
        assert_ne!(n.model, NoiseModel::Isotropic);
        let sz = n.covariance[(5, 5)].sqrt();
        assert!((sz / 5e-3 - 1.0).abs() < 0.3, "{sz}");
        // The whitened residuals have unit variance.
        let mean_sq: f64 =
            e.iter().map(|v| n.normalize(v).norm_squared()).sum::<f64>() / e.len() as f64;
        assert!((mean_sq - 6.0).abs() < 1e-6, "{mean_sq}");
    }

    #[test]
    fn too_few_residuals_for_a_full_covariance() {
        let e = samples(5, [1.0; 6], 3);
        assert!(Noise::fit(NoiseModel::Full, &e).is_none());
        assert!(Noise::fit(NoiseModel::PerAxis, &e).is_some());
    }
}
