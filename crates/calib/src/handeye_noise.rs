//! The noise of the target poses, as the refinement models it: a zero-mean Gaussian on each station's
//! residual `e_i = [log(R_meas R_predᵀ); t_meas − t_pred]` (rotation in radians, translation in metres,
//! both in the camera frame: a left perturbation of `camera_from_target`), with a covariance `Σ` that is
//! estimated from the residuals.
//!
//! Four models of `Σ`, by their number of free parameters k: [`NoiseModel::Isotropic`] (one σ for the
//! rotation, one for the translation, k = 2), [`NoiseModel::PerAxis`] (one σ per camera axis and
//! component, k = 6), [`NoiseModel::Full`] (any 6x6 covariance, k = 21), and [`NoiseModel::WithRobot`]
//! (k = 3): the isotropic target-pose noise plus an isotropic rotation error of the robot's flange pose,
//! which reaches each station's residual through its own Jacobian `H_i` (6x3), so that
//! `Σ_i = Σ_target + σ_robot² H_i H_iᵀ`. A flange that is a little mis-oriented moves the target in the
//! camera by the flange-to-target lever arm: translation residuals correlated with rotation ones, with a
//! pattern that changes from station to station, which no single camera-frame covariance describes. (The
//! robot's translation error needs no parameter of its own: it reaches the residual rotated, as more
//! isotropic translation noise.) The first three fits are projections of the residuals' scatter matrix
//! `S = Σ e eᵀ / m`, the fourth is by Fisher scoring; the refinement picks the one with the
//! lowest Bayesian information criterion `BIC = Σ_i (log det Σ_i + e_iᵀ Σ_i⁻¹ e_i) + k log(6m)` unless a
//! model is given, so that an isotropic noise (as in the OpenCV benchmark) keeps the 2-parameter model,
//! a marker whose depth or in-plane axes are worse measured gets weights per axis, and a robot whose
//! flange orientation is off gets its lever arms. (The flange's rotation reaches the rotation residual
//! as a rotation, indistinguishable there from target noise: only the lever arm tells them apart, so a
//! target close to the flange, as in most eye-to-hand set-ups, leaves the split weakly determined and
//! BIC keeps the simpler model unless the data insist.)

use cellscan_geom::{Mat6, Vec6};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// The smallest standard deviation a fit may give (so that exact data stay finite).
const FLOOR: f64 = 1e-9;

/// How a station's residual moves with a rotation error of the robot's flange pose (6x3).
pub type RobotJacobian = SMatrix<f64, 6, 3>;

/// Which covariance the refinement fits to the target-pose residuals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseModel {
    /// One σ for the three rotation components, one for the three translation components.
    Isotropic,
    /// One σ per component (three rotation, three translation; camera axes).
    PerAxis,
    /// A full 6x6 covariance (correlations between axes and between rotation and translation).
    Full,
    /// Isotropic target-pose noise plus an isotropic rotation error of the robot's flange pose.
    WithRobot,
}

impl NoiseModel {
    /// Every model, in the order BIC compares them.
    pub const ALL: [NoiseModel; 4] = [
        NoiseModel::Isotropic,
        NoiseModel::PerAxis,
        NoiseModel::Full,
        NoiseModel::WithRobot,
    ];

    /// The model of a [`NoiseModel::name`].
    pub fn from_name(name: &str) -> Option<NoiseModel> {
        NoiseModel::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Free parameters of the model.
    pub fn parameters(self) -> usize {
        match self {
            NoiseModel::Isotropic => 2,
            NoiseModel::PerAxis => 6,
            NoiseModel::Full => 21,
            NoiseModel::WithRobot => 3,
        }
    }

    /// The model's name, as reports print it.
    pub fn name(self) -> &'static str {
        match self {
            NoiseModel::Isotropic => "isotropic",
            NoiseModel::PerAxis => "per-axis",
            NoiseModel::Full => "full",
            NoiseModel::WithRobot => "with-robot",
        }
    }
}

/// A fitted noise: the model and its covariance of `[rotation (rad); translation (m)]`, camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Noise {
    /// The model the covariance was fitted with.
    pub model: NoiseModel,
    /// The covariance of the target poses (without the robot's part).
    pub covariance: Mat6,
    /// σ of the robot flange's rotation error, radians ([`NoiseModel::WithRobot`] only).
    pub robot_rotation_sigma_rad: Option<f64>,
    /// `W` with `Wᵀ W = Σ⁻¹`: `W e` is the normalized (whitened) residual.
    whiten: Mat6,
    /// Per station `W_i` with `W_iᵀ W_i = Σ_i⁻¹` ([`NoiseModel::WithRobot`], after [`Noise::for_stations`]).
    station_whiten: Vec<Mat6>,
}

impl Noise {
    /// The isotropic noise of standard deviations `sigma = (rotation rad, translation m)` per component.
    pub fn isotropic(sigma: (f64, f64)) -> Noise {
        let (r, t) = (sigma.0.max(FLOOR), sigma.1.max(FLOOR));
        let d = Vec6::new(r, r, r, t, t, t);
        Noise {
            model: NoiseModel::Isotropic,
            covariance: Mat6::from_diagonal(&d.component_mul(&d)),
            robot_rotation_sigma_rad: None,
            whiten: Mat6::from_diagonal(&d.map(|v| 1.0 / v)),
            station_whiten: Vec::new(),
        }
    }

    /// The maximum-likelihood fit of `model` to the residuals `e` (`robot`: each one's
    /// [`RobotJacobian`], used by [`NoiseModel::WithRobot`] only); `None` for fewer residuals than the
    /// model needs (a full covariance from fewer than 12 stations is not trusted, the with-robot model
    /// needs 4) or a singular fit.
    /// A [`NoiseModel::WithRobot`] noise normalizes per station once [`Noise::for_stations`] has given
    /// it every station's Jacobian.
    pub fn fit(model: NoiseModel, e: &[Vec6], robot: &[RobotJacobian]) -> Option<Noise> {
        let m = e.len();
        let needed = match model {
            NoiseModel::Isotropic | NoiseModel::PerAxis => 2,
            NoiseModel::WithRobot => 4,
            NoiseModel::Full => 12,
        };
        if m < needed || (model == NoiseModel::WithRobot && robot.len() != m) {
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
            NoiseModel::WithRobot => return Some(fit_with_robot(e, robot, &s)),
            NoiseModel::PerAxis => Mat6::from_diagonal(&s.diagonal().map(|v| v.max(floor2))),
            NoiseModel::Full => s + Mat6::identity() * floor2,
        };
        let l = covariance.cholesky()?.l();
        let whiten = l.try_inverse()?;
        Some(Noise {
            model,
            covariance,
            robot_rotation_sigma_rad: None,
            whiten,
            station_whiten: Vec::new(),
        })
    }

    /// The fit of every model to `e`, the one with the lowest BIC.
    pub fn select(e: &[Vec6], robot: &[RobotJacobian]) -> Option<Noise> {
        NoiseModel::ALL
            .into_iter()
            .filter_map(|model| Noise::fit(model, e, robot))
            .map(|n| (n.bic(e, robot), n))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, n)| n)
    }

    /// This noise with each station's normalization built from its `robot` Jacobian (every station of
    /// the chain, in order); the other models normalize alike at every station and are returned as they are.
    pub fn for_stations(mut self, robot: &[RobotJacobian]) -> Noise {
        if let Some(sigma) = self.robot_rotation_sigma_rad {
            self.station_whiten = robot
                .iter()
                .map(|h| whitening_of(&self.station_covariance(sigma, h)))
                .collect();
        }
        self
    }

    /// The Bayesian information criterion of this noise on the residuals `e` (lower is better).
    pub fn bic(&self, e: &[Vec6], robot: &[RobotJacobian]) -> f64 {
        debug_assert!(self.robot_rotation_sigma_rad.is_none() || robot.len() == e.len());
        let m = e.len() as f64;
        let penalty = self.model.parameters() as f64 * (6.0 * m).ln();
        let fit: f64 = match self.robot_rotation_sigma_rad {
            Some(sigma) => e
                .iter()
                .zip(robot)
                .map(|(v, h)| {
                    let w = whitening_of(&self.station_covariance(sigma, h));
                    -2.0 * log_det(&w) + (w * v).norm_squared()
                })
                .sum(),
            None => {
                -2.0 * m * log_det(&self.whiten)
                    + e.iter()
                        .map(|v| (self.whiten * v).norm_squared())
                        .sum::<f64>()
            }
        };
        fit + penalty
    }

    /// The normalized residual `W_i e` of station i (a 6-D standard normal under this noise); `station`
    /// is the index in the chain the noise was built for ([`Noise::for_stations`]).
    pub fn normalize(&self, station: usize, e: &Vec6) -> Vec6 {
        self.whitening(station) * e
    }

    /// `W_i`, with `W_iᵀ W_i = Σ_i⁻¹`.
    pub(crate) fn whitening(&self, station: usize) -> &Mat6 {
        debug_assert!(
            self.robot_rotation_sigma_rad.is_none() || station < self.station_whiten.len(),
            "a with-robot noise normalizes only the stations for_stations was given"
        );
        self.station_whiten.get(station).unwrap_or(&self.whiten)
    }

    /// The root-mean-square standard deviation of the target rotation components, radians.
    pub fn rotation_sigma_rad(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(0, 0).trace() / 3.0).sqrt()
    }

    /// The root-mean-square standard deviation of the translation components, metres.
    pub fn translation_sigma_m(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(3, 3).trace() / 3.0).sqrt()
    }

    /// How far the noise moved from `other`'s: the largest relative change of a standard deviation.
    pub(crate) fn moved_from(&self, other: &Noise) -> f64 {
        let robot = |n: &Noise| n.robot_rotation_sigma_rad.unwrap_or(0.0);
        (0..6)
            .map(|k| {
                let (a, b) = (
                    self.covariance[(k, k)].sqrt(),
                    other.covariance[(k, k)].sqrt(),
                );
                (a - b).abs() / b.max(FLOOR)
            })
            .fold(0.0, f64::max)
            .max((robot(self) - robot(other)).abs() / robot(other).max(FLOOR))
    }

    fn station_covariance(&self, robot_sigma: f64, h: &RobotJacobian) -> Mat6 {
        self.covariance + h * h.transpose() * (robot_sigma * robot_sigma)
    }
}

/// `log det W` of a triangular `W` (`−2 log det W = log det Σ`).
fn log_det(w: &Mat6) -> f64 {
    (0..6).map(|k| w[(k, k)].abs().ln()).sum()
}

/// `L⁻¹` of the Cholesky factor of `c` (floored on the diagonal if `c` is not positive definite).
fn whitening_of(c: &Mat6) -> Mat6 {
    let l = c
        .cholesky()
        .or_else(|| (c + Mat6::identity() * FLOOR * FLOOR).cholesky())
        .map(|ch| ch.l())
        .unwrap_or_else(|| Mat6::from_diagonal(&c.diagonal().map(|v| v.max(FLOOR * FLOOR).sqrt())));
    l.try_inverse().unwrap_or_else(Mat6::identity)
}

/// The maximum-likelihood `(a, b, c)` of `e_i ~ N(0, Σ_i)`, `Σ_i = diag(a I, b I) + c H_i H_iᵀ` (target
/// rotation and translation variances, flange rotation variance), by Fisher scoring from an even split
/// of the rotation variance: each step solves the 3x3 system `F Δ = g` of the score `g_k = ½ Σ_i
/// (e_iᵀ Σ_i⁻¹ ∂_k Σ_i Σ_i⁻¹ e_i − tr(Σ_i⁻¹ ∂_k Σ_i))` and the Fisher information `F_kl = ½ Σ_i tr(Σ_i⁻¹
/// ∂_k Σ_i Σ_i⁻¹ ∂_l Σ_i)`, halved until the likelihood rises and the variances stay positive; at most
/// 30 steps, stopping once no variance moves by 0.01 %.
fn fit_with_robot(e: &[Vec6], robot: &[RobotJacobian], s: &Mat6) -> Noise {
    let floor2 = FLOOR * FLOOR;
    let rotation = (s[(0, 0)] + s[(1, 1)] + s[(2, 2)]) / 3.0;
    let mut theta = Vector3::new(
        (0.5 * rotation).max(floor2),
        ((s[(3, 3)] + s[(4, 4)] + s[(5, 5)]) / 3.0).max(floor2),
        (0.5 * rotation).max(floor2),
    );
    let rot = Mat6::from_diagonal(&Vec6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0));
    let tra = Mat6::from_diagonal(&Vec6::new(0.0, 0.0, 0.0, 1.0, 1.0, 1.0));
    let hht: Vec<Mat6> = robot.iter().map(|h| h * h.transpose()).collect();
    let covariance = |t: &Vector3<f64>, i: usize| rot * t[0] + tra * t[1] + hht[i] * t[2];
    let log_likelihood = |t: &Vector3<f64>| -> f64 {
        let mut sum = 0.0;
        for (i, v) in e.iter().enumerate() {
            let Some(ch) = covariance(t, i).cholesky() else {
                return f64::NEG_INFINITY;
            };
            let log_det: f64 = (0..6).map(|k| 2.0 * ch.l()[(k, k)].ln()).sum();
            sum -= 0.5 * (log_det + v.dot(&ch.solve(v)));
        }
        sum
    };
    let mut current = log_likelihood(&theta);
    for _ in 0..30 {
        let mut g = Vector3::zeros();
        let mut f = Matrix3::zeros();
        for (i, v) in e.iter().enumerate() {
            let Some(inv) = covariance(&theta, i).cholesky().map(|c| c.inverse()) else {
                continue;
            };
            let w = inv * v;
            let parts = [inv * rot, inv * tra, inv * hht[i]];
            let dirs = [&rot, &tra, &hht[i]];
            for k in 0..3 {
                g[k] += 0.5 * (w.dot(&(dirs[k] * w)) - parts[k].trace());
                for l in k..3 {
                    let fkl = 0.5 * (parts[k] * parts[l]).trace();
                    f[(k, l)] += fkl;
                    f[(l, k)] = f[(k, l)];
                }
            }
        }
        let Some(step) = f.cholesky().map(|c| c.solve(&g)) else {
            break;
        };
        let mut scale = 1.0;
        let mut moved = None;
        for _ in 0..20 {
            let next = (theta + step * scale).map(|v| v.max(floor2));
            let ll = log_likelihood(&next);
            if ll >= current {
                moved = Some(
                    (0..3)
                        .map(|k| (next[k] - theta[k]).abs() / theta[k])
                        .fold(0.0, f64::max),
                );
                (theta, current) = (next, ll);
                break;
            }
            scale *= 0.5;
        }
        if moved.is_none_or(|m| m < 1e-4) {
            break;
        }
    }
    let mut noise = Noise::isotropic((theta[0].sqrt(), theta[1].sqrt()));
    noise.model = NoiseModel::WithRobot;
    noise.robot_rotation_sigma_rad = Some(theta[2].sqrt());
    noise
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use cellscan_geom::Vec3;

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
        let n = Noise::select(&e, &[]).unwrap();
        assert_eq!(n.model, NoiseModel::Isotropic);
        assert!((n.rotation_sigma_rad() / 1e-3 - 1.0).abs() < 0.3);
    }

    #[test]
    fn a_worse_axis_gets_its_own_sigma() {
        let e = samples(40, [1e-3, 1e-3, 1e-3, 5e-4, 5e-4, 5e-3], 2);
        let n = Noise::select(&e, &[]).unwrap();
        assert_ne!(n.model, NoiseModel::Isotropic);
        let sz = n.covariance[(5, 5)].sqrt();
        assert!((sz / 5e-3 - 1.0).abs() < 0.3, "{sz}");
        // The whitened residuals have unit variance.
        let mean_sq: f64 = e
            .iter()
            .map(|v| n.normalize(0, v).norm_squared())
            .sum::<f64>()
            / e.len() as f64;
        assert!((mean_sq - 6.0).abs() < 1e-6, "{mean_sq}");
    }

    #[test]
    fn too_few_residuals_for_a_full_covariance() {
        let e = samples(5, [1.0; 6], 3);
        assert!(Noise::fit(NoiseModel::Full, &e, &[]).is_none());
        assert!(Noise::fit(NoiseModel::PerAxis, &e, &[]).is_some());
    }

    #[test]
    fn the_robot_model_finds_the_flange_error_behind_lever_arms() {
        // e = u + H w: target noise 1 mrad / 0.5 mm, flange rotation 2 mrad through lever arms of 0.3-0.6 m.
        let (m, robot_sigma) = (300, 2e-3);
        let mut rng = Rng::new(7);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let robot: Vec<RobotJacobian> = (0..m)
            .map(|_| {
                let q = cellscan_geom::so3_exp(&Vec3::new(
                    uniform() * 3.0,
                    uniform() * 3.0,
                    uniform() * 3.0,
                ));
                let arm = Vec3::new(uniform() - 0.5, uniform() - 0.5, 0.3 + 0.3 * uniform());
                let rot = q.to_rotation_matrix().into_inner();
                let mut h = RobotJacobian::zeros();
                h.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-rot));
                h.fixed_view_mut::<3, 3>(3, 0)
                    .copy_from(&(cellscan_geom::hat(&arm) * rot));
                h
            })
            .collect();
        let u = samples(m, [1e-3, 1e-3, 1e-3, 5e-4, 5e-4, 5e-4], 8);
        let w = samples(m, [robot_sigma, robot_sigma, robot_sigma, 0.0, 0.0, 0.0], 9);
        let e: Vec<Vec6> = (0..m)
            .map(|i| u[i] + robot[i] * w[i].fixed_rows::<3>(0))
            .collect();
        let n = Noise::select(&e, &robot).unwrap();
        assert_eq!(n.model, NoiseModel::WithRobot);
        let got = n.robot_rotation_sigma_rad.unwrap();
        assert!((got / robot_sigma - 1.0).abs() < 0.15, "{got}");
        assert!(
            (n.rotation_sigma_rad() / 1e-3 - 1.0).abs() < 0.25,
            "{}",
            n.rotation_sigma_rad()
        );
        assert!(
            (n.translation_sigma_m() / 5e-4 - 1.0).abs() < 0.15,
            "{}",
            n.translation_sigma_m()
        );
        // Per station, the normalized residuals are 6-D standard normals.
        let n = n.for_stations(&robot);
        let mean_sq: f64 = e
            .iter()
            .enumerate()
            .map(|(i, v)| n.normalize(i, v).norm_squared())
            .sum::<f64>()
            / m as f64;
        assert!((mean_sq - 6.0).abs() < 0.5, "{mean_sq}");
        // Without a flange error the isotropic model is kept.
        assert_eq!(
            Noise::select(&u, &robot).unwrap().model,
            NoiseModel::Isotropic
        );
    }
}
