//! The refinement's least-squares machinery: station residuals under a noise model, the normal
//! equations by central differences, and one Levenberg-Marquardt solve with per-station weights.

use crate::handeye_noise::Noise;
use crate::handeye_refine::{Mat12, RefineParams, station_error};
use crate::motion::Chain;
use cellscan_geom::{Iso3, Mat6, Vec6, se3_exp};
use nalgebra::{DMatrix, DVector, SVector};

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
        .map(|e| noise.normalize(e))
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

/// The normalized residuals and their Jacobian (6n x 12, unweighted) at (x, y), by central differences.
fn jacobian(chain: &Chain, x: &Iso3, y: &Iso3, noise: &Noise) -> (Vec<Vec6>, DMatrix<f64>) {
    const H: f64 = 1e-6;
    let n = chain.len();
    let r0 = residuals(chain, x, y, noise);
    let mut jac = DMatrix::<f64>::zeros(6 * n, 12);
    for k in 0..12 {
        let mut d = SVector::<f64, 12>::zeros();
        d[k] = H;
        let (xp, yp) = apply(x, y, &d);
        let (xm, ym) = apply(x, y, &(-d));
        let rp = residuals(chain, &xp, &yp, noise);
        let rm = residuals(chain, &xm, &ym, noise);
        for i in 0..n {
            for c in 0..6 {
                jac[(6 * i + c, k)] = (rp[i][c] - rm[i][c]) / (2.0 * H);
            }
        }
    }
    (r0, jac)
}

/// `JᵀWJ` and `JᵀWr` at (x, y), J by central differences.
pub(crate) fn normal_equations(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    weights: &[f64],
) -> (Mat12, SVector<f64, 12>) {
    let n = chain.len();
    let (r0, mut jac) = jacobian(chain, x, y, noise);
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

/// Each station's outlier score: its normalized residual studentized, so that under the noise model
/// every score is distributed as the norm of a 6-D standard normal whatever the station's leverage.
///
/// A fitted station's residual has covariance `I − H_ii` (the fit pulls towards it), one left out of
/// the fit `I + H_ii` (the fit's own error adds), with `H_ii = J_i (Σ_kept J_jᵀ J_j)⁻¹ J_iᵀ`; the score
/// is `√(r_iᵀ C_i⁻¹ r_i)`. When the noise was estimated from these residuals (`noise_estimated`), its
/// variance is biased low by the 12 fitted unknowns, so the squared score is scaled by `(6m − 12)/(6m)`
/// over the m kept stations. Without the correction a plain normalized residual over-scores low-leverage
/// stations: on 100 trials of 15 stations of pure Gaussian noise 2-7 % had a station past 5.
pub(crate) fn station_scores(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    keep: &[bool],
    noise_estimated: bool,
) -> Vec<f64> {
    let n = chain.len();
    let (r, jac) = jacobian(chain, x, y, noise);
    let block = |i: usize| jac.rows(6 * i, 6).clone_owned();
    let mut jtj = DMatrix::<f64>::zeros(12, 12);
    for i in (0..n).filter(|&i| keep[i]) {
        let j = block(i);
        jtj += j.transpose() * &j;
    }
    let m = keep.iter().filter(|&&k| k).count();
    let scale = if noise_estimated && 6 * m > 12 {
        (6 * m - 12) as f64 / (6 * m) as f64
    } else {
        1.0
    };
    let Some(inverse) = jtj.try_inverse() else {
        return r.iter().map(|v| v.norm() * scale.sqrt()).collect();
    };
    (0..n)
        .map(|i| {
            let j = block(i);
            let h = &j * &inverse * j.transpose();
            let sign = if keep[i] { -1.0 } else { 1.0 };
            let c = Mat6::from_fn(|a, b| f64::from(u8::from(a == b)) + sign * h[(a, b)]);
            // A direction the fit reproduces exactly (leverage 1) carries no test: floor its variance.
            let eig = c.symmetric_eigen();
            let s2: f64 = (0..6)
                .map(|k| {
                    let u = eig.eigenvectors.column(k);
                    u.dot(&r[i]).powi(2) / eig.eigenvalues[k].max(0.01)
                })
                .sum();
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
