//! The refinement's least-squares machinery: station residuals under a noise model, the normal
//! equations by central differences, and one Levenberg-Marquardt solve with per-station weights.

use crate::handeye_noise::Noise;
use crate::handeye_refine::{Mat12, RefineParams, station_error};
use crate::motion::Chain;
use cellscan_geom::{Iso3, Vec6, se3_exp};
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

/// `JᵀWJ` and `JᵀWr` at (x, y), J by central differences.
pub(crate) fn normal_equations(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    weights: &[f64],
) -> (Mat12, SVector<f64, 12>) {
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
