//! The refinement's least-squares machinery: station residuals under a noise model, the normal
//! equations from analytic Jacobians, studentized outlier scores, and one Levenberg-Marquardt solve with per-station weights.

use crate::Mount;
use crate::handeye_noise::{Noise, RobotJacobian};
use crate::handeye_refine::{Mat12, RefineParams, station_error};
use crate::motion::Chain;
use cellscan_geom::{
    Iso3, Mat3, Mat6, Vec3, Vec6, hat, se3_exp, so3_exp, so3_left_jacobian_inv, so3_log,
};
use nalgebra::{SMatrix, SVector};

/// The raw residual `[rotation; translation]` of every station.
pub(crate) fn errors(chain: &Chain, x: &Iso3, y: &Iso3) -> Vec<Vec6> {
    (0..chain.len())
        .map(|i| {
            let (r, t) = station_error(chain, i, x, y);
            Vec6::new(r.x, r.y, r.z, t.x, t.y, t.z)
        })
        .collect()
}

/// The normalized residual of every station under `noise`.
fn residuals(chain: &Chain, x: &Iso3, y: &Iso3, noise: &Noise) -> Vec<Vec6> {
    errors(chain, x, y)
        .iter()
        .enumerate()
        .map(|(i, e)| noise.normalize(i, e))
        .collect()
}

/// `|r_i|` of every station under `noise`.
pub(crate) fn normalized_norms(chain: &Chain, x: &Iso3, y: &Iso3, noise: &Noise) -> Vec<f64> {
    residuals(chain, x, y, noise)
        .iter()
        .map(|r| r.norm())
        .collect()
}

pub(crate) fn cost(chain: &Chain, x: &Iso3, y: &Iso3, noise: &Noise, weights: &[f64]) -> f64 {
    weighted_cost(chain, x, y, noise, &|i, _| {
        weights.get(i).copied().unwrap_or(0.0)
    })
}

/// `Σ w(i, |r_i|) |r_i|²`: the (IRLS) cost an LM step must lower.
fn weighted_cost(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    weight: &dyn Fn(usize, f64) -> f64,
) -> f64 {
    residuals(chain, x, y, noise)
        .iter()
        .enumerate()
        .map(|(i, r)| weight(i, r.norm()) * r.norm_squared())
        .sum()
}

fn apply(x: &Iso3, y: &Iso3, delta: &SVector<f64, 12>) -> (Iso3, Iso3) {
    let dx = Vec6::from_iterator(delta.iter().take(6).copied());
    let dy = Vec6::from_iterator(delta.iter().skip(6).copied());
    (x * se3_exp(&dx), y * se3_exp(&dy))
}

/// One station's 6x12 Jacobian of its normalized residual over `[δ_x; δ_y]`.
type Block = SMatrix<f64, 6, 12>;

/// The normalized residuals and their Jacobians at (x, y), analytic: with `P = x⁻¹ hand⁻¹ y` and
/// right perturbations, `P' = exp(−δ_x) P exp(δ_y)`, so to first order the rotation residual
/// `φ = log(R_e R_Pᵀ)` moves by `J_r⁻¹(φ) (ω_x − R_P ω_y)` and the translation residual
/// `t_e − t_P` by `−[t_P]× ω_x + v_x − R_P v_y`.
fn jacobian(chain: &Chain, x: &Iso3, y: &Iso3, noise: &Noise) -> (Vec<Vec6>, Vec<Block>) {
    let x_inv = x.inverse();
    (0..chain.len())
        .map(|i| {
            let predicted = x_inv * chain.hand[i].inverse() * y;
            let e = &chain.eye[i];
            let phi = so3_log(&(e.rotation * predicted.rotation.inverse()));
            let dt = e.translation.vector - predicted.translation.vector;
            let error = Vec6::new(phi.x, phi.y, phi.z, dt.x, dt.y, dt.z);
            let jr_inv = so3_left_jacobian_inv(&(-phi));
            let rp = predicted.rotation.to_rotation_matrix().into_inner();
            let mut j = Block::zeros();
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&jr_inv);
            j.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-jr_inv * rp));
            j.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&(-hat(&predicted.translation.vector)));
            j.fixed_view_mut::<3, 3>(3, 3).copy_from(&Mat3::identity());
            j.fixed_view_mut::<3, 3>(3, 9).copy_from(&(-rp));
            (noise.normalize(i, &error), noise.whitening(i) * j)
        })
        .unzip()
}

/// Each station's [`RobotJacobian`]: how its (unnormalized) residual moves with a rotation error `ω` of
/// the robot's flange pose, `R_flange ← exp(ω) R_flange` in the base frame with the flange's position
/// kept (how a robot's orientation error is stated), by central differences.
pub(crate) fn robot_jacobians(chain: &Chain, x: &Iso3, y: &Iso3) -> Vec<RobotJacobian> {
    const H: f64 = 1e-6;
    let x_inv = x.inverse();
    (0..chain.len())
        .map(|i| {
            let residual = |w: Vec3| {
                // The chain's hand is base_from_flange (eye-in-hand) or its inverse (eye-to-hand).
                let flange = match chain.mount {
                    Mount::EyeInHand => chain.hand[i],
                    Mount::EyeToHand => chain.hand[i].inverse(),
                };
                let moved = Iso3::from_parts(flange.translation, so3_exp(&w) * flange.rotation);
                let hand = match chain.mount {
                    Mount::EyeInHand => moved,
                    Mount::EyeToHand => moved.inverse(),
                };
                let predicted = x_inv * hand.inverse() * y;
                let e = &chain.eye[i];
                let phi = so3_log(&(e.rotation * predicted.rotation.inverse()));
                let dt = e.translation.vector - predicted.translation.vector;
                Vec6::new(phi.x, phi.y, phi.z, dt.x, dt.y, dt.z)
            };
            let mut j = RobotJacobian::zeros();
            for k in 0..3 {
                let mut d = Vec3::zeros();
                d[k] = H;
                j.set_column(k, &((residual(d) - residual(-d)) / (2.0 * H)));
            }
            j
        })
        .collect()
}

/// `JᵀWJ` and `JᵀWr` at (x, y).
pub(crate) fn normal_equations(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    weights: &[f64],
) -> (Mat12, SVector<f64, 12>) {
    let (r, jac) = jacobian(chain, x, y, noise);
    let mut jtj = Mat12::zeros();
    let mut jtr = SVector::<f64, 12>::zeros();
    for ((j, r), &w) in jac.iter().zip(&r).zip(weights) {
        let jt = j.transpose();
        jtj += jt * j * w;
        jtr += jt * r * w;
    }
    (jtj, jtr)
}

/// Each station's outlier score: its normalized residual studentized, so that under a known noise every
/// score is distributed as the norm of a 6-D standard normal whatever the station's leverage (under a
/// noise estimated from the same residuals, with the heavier tail of an F distribution).
///
/// A fitted station's residual has covariance `I − H_ii` (the fit pulls towards it), one left out of
/// the fit `I + H_ii` (the fit's own error adds), with `H_ii = J_i (Σ_kept J_jᵀ J_j)⁻¹ J_iᵀ`; the score
/// is `√(r_iᵀ C_i⁻¹ r_i)`. When the noise was estimated from these residuals (`noise_estimated`), its
/// variance is biased low by the 12 fitted unknowns, so the squared score is scaled by `(6m − 12)/(6m)`
/// over the m kept stations. Without the correction a plain normalized residual over-scores low-leverage
/// stations: on 100 trials of 15 stations of pure Gaussian noise 2-7 % had a station past 5. A direction
/// of leverage near 1 (a Cholesky pivot of `C_i` under 0.1) is tested on `C_i`'s eigenvalues floored at 0.01.
pub(crate) fn station_scores(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    keep: &[bool],
    noise_estimated: bool,
) -> Vec<f64> {
    let (r, blocks) = jacobian(chain, x, y, noise);
    let jtj: Mat12 = blocks
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(j, _)| j.transpose() * j)
        .sum();
    let m = keep.iter().filter(|&&k| k).count();
    let scale = if noise_estimated && 6 * m > 12 {
        (6 * m - 12) as f64 / (6 * m) as f64
    } else {
        1.0
    };
    let Some(inverse) = jtj.try_inverse() else {
        return r.iter().map(|v| v.norm() * scale.sqrt()).collect();
    };
    blocks
        .iter()
        .zip(keep)
        .zip(&r)
        .map(|((j, &kept), r)| {
            let h: Mat6 = j * inverse * j.transpose();
            let c = if kept {
                Mat6::identity() - h
            } else {
                Mat6::identity() + h
            };
            let s2 = match c.cholesky() {
                Some(l) if (0..6).all(|k| l.l()[(k, k)] > 0.1) => l.solve(r).dot(r),
                // A direction the fit reproduces (leverage near 1) carries no test: floor its variance.
                _ => {
                    let eig = c.symmetric_eigen();
                    (0..6)
                        .map(|k| {
                            eig.eigenvectors.column(k).dot(r).powi(2) / eig.eigenvalues[k].max(0.01)
                        })
                        .sum()
                }
            };
            (s2 * scale).sqrt()
        })
        .collect()
}

/// One LM solve at a fixed noise with the weights `weight(station, |r|)`; returns (x, y,
/// iterations, converged).
pub(crate) fn lm(
    chain: &Chain,
    mut x: Iso3,
    mut y: Iso3,
    noise: &Noise,
    params: &RefineParams,
    weight: &dyn Fn(usize, f64) -> f64,
) -> (Iso3, Iso3, u32, bool) {
    let mut lambda = 1e-4;
    let mut current = weighted_cost(chain, &x, &y, noise, weight);
    for it in 0..params.max_iterations {
        let weights: Vec<f64> = normalized_norms(chain, &x, &y, noise)
            .iter()
            .enumerate()
            .map(|(i, &s)| weight(i, s))
            .collect();
        let (jtj, jtr) = normal_equations(chain, &x, &y, noise, &weights);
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
            let candidate = weighted_cost(chain, &nx, &ny, noise, weight);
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
    fn the_analytic_jacobian_matches_central_differences() {
        let pose =
            |w: [f64; 3], t: [f64; 3]| se3_exp(&Vec6::new(w[0], w[1], w[2], t[0], t[1], t[2]));
        let x = pose([0.3, -0.2, 0.5], [0.05, -0.02, 0.1]);
        let y = pose([0.1, 0.4, -2.0], [0.7, 0.1, 0.05]);
        let hand: Vec<Iso3> = (0..4)
            .map(|k| {
                let k = k as f64;
                pose([0.2 * k, -0.3, 0.1 * k], [0.3, 0.1 * k, 0.4])
            })
            .collect();
        // Measured target poses a few degrees and millimetres off the model's.
        let eye: Vec<Iso3> = hand
            .iter()
            .enumerate()
            .map(|(k, h)| {
                let k = k as f64;
                pose([0.03, -0.02 * k, 0.05], [0.002, 0.001 * k, -0.003])
                    * x.inverse()
                    * h.inverse()
                    * y
            })
            .collect();
        let chain = Chain {
            mount: crate::Mount::EyeInHand,
            hand,
            eye,
        };
        let noise = Noise::isotropic((0.01, 0.002));
        let (_, analytic) = jacobian(&chain, &x, &y, &noise);
        const H: f64 = 1e-6;
        for k in 0..12 {
            let mut d = SVector::<f64, 12>::zeros();
            d[k] = H;
            let (xp, yp) = apply(&x, &y, &d);
            let (xm, ym) = apply(&x, &y, &(-d));
            let rp = residuals(&chain, &xp, &yp, &noise);
            let rm = residuals(&chain, &xm, &ym, &noise);
            for i in 0..chain.len() {
                let numeric: Vec6 = (rp[i] - rm[i]) / (2.0 * H);
                let column: Vec6 = analytic[i].column(k).into_owned();
                assert!(
                    (numeric - column).norm() < 1e-5 * (1.0 + numeric.norm()),
                    "station {i}, column {k}: {numeric:?} vs {column:?}"
                );
            }
        }
    }
}
