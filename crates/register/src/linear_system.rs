//! The normal equations of one or many residuals, `H δ = −b`, summed over correspondences.
//!
//! Summation order is fixed (chunks of [`CHUNK`] pairs summed in index order, then the chunk sums in
//! chunk order), so the total is bit-identical whatever the number of rayon threads.

use cellscan_geom::{Mat6, Vec6};
use nalgebra::{Matrix3x6, Vector3};
use rayon::prelude::*;
use std::iter::Sum;
use std::ops::{Add, AddAssign};

/// Pairs per chunk of the deterministic parallel reduction.
pub const CHUNK: usize = 2048;

/// `H = Σ Jᵀ W J`, `b = Σ Jᵀ W r`, `error = Σ ½ rᵀ W r` (or `Σ ρ(|r|)` under a robust kernel) and the
/// number of residuals summed (`inliers`), over a perturbation δ = `[ω; v]` of `target_from_source`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSystem {
    /// Gauss-Newton approximation of the Hessian, 6x6 over `[ω; v]`.
    pub h: Mat6,
    /// Gradient, over `[ω; v]`.
    pub b: Vec6,
    /// Objective value (half the weighted squared residuals).
    pub error: f64,
    /// Number of residuals (correspondences) summed.
    pub inliers: u32,
}

impl Default for LinearSystem {
    fn default() -> Self {
        Self {
            h: Mat6::zeros(),
            b: Vec6::zeros(),
            error: 0.0,
            inliers: 0,
        }
    }
}

impl LinearSystem {
    /// One scalar residual `r` with Jacobian row `j` and weight `w`.
    #[inline]
    pub fn from_scalar(j: &Vec6, r: f64, w: f64) -> Self {
        let wj = j * w;
        Self {
            h: wj * j.transpose(),
            b: wj * r,
            error: 0.5 * w * r * r,
            inliers: 1,
        }
    }

    /// One 3-vector residual `r` with Jacobian `j` (3x6) and symmetric weight matrix `m`.
    #[inline]
    pub fn from_vector(j: &Matrix3x6<f64>, r: &Vector3<f64>, m: &nalgebra::Matrix3<f64>) -> Self {
        let jt_m = j.transpose() * m;
        Self {
            h: jt_m * j,
            b: jt_m * r,
            error: 0.5 * r.dot(&(m * r)),
            inliers: 1,
        }
    }

    /// Scales `h`, `b` (IRLS weight) and replaces the error (robust cost) of a single residual.
    #[inline]
    pub fn reweighted(mut self, weight: f64, error: f64) -> Self {
        self.h *= weight;
        self.b *= weight;
        self.error = error;
        self
    }
}

impl AddAssign for LinearSystem {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.h += o.h;
        self.b += o.b;
        self.error += o.error;
        self.inliers += o.inliers;
    }
}

impl Add for LinearSystem {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}

impl Sum for LinearSystem {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::default(), Add::add)
    }
}

/// Sums `f(item)` over `items` in parallel, in a fixed order (bit-identical for any thread count).
pub fn reduce_ordered<T: Sync>(
    items: &[T],
    f: impl Fn(&T) -> Option<LinearSystem> + Sync,
) -> LinearSystem {
    if items.len() <= CHUNK {
        // One chunk: the same sum without handing it to the thread pool (tiny clouds).
        return items
            .iter()
            .filter_map(&f)
            .fold(LinearSystem::default(), |mut a, s| {
                a += s;
                a
            });
    }
    let partial: Vec<LinearSystem> = items
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut acc = LinearSystem::default();
            for item in chunk {
                if let Some(s) = f(item) {
                    acc += s;
                }
            }
            acc
        })
        .collect();
    partial.into_iter().sum()
}

/// Sums the scalar `f(item)` in the same fixed order as [`reduce_ordered`]; `None` items are skipped.
pub fn sum_ordered<T: Sync>(items: &[T], f: impl Fn(&T) -> Option<f64> + Sync) -> f64 {
    if items.len() <= CHUNK {
        return items.iter().filter_map(&f).sum::<f64>();
    }
    let partial: Vec<f64> = items
        .par_chunks(CHUNK)
        .map(|chunk| chunk.iter().filter_map(&f).sum::<f64>())
        .collect();
    partial.into_iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_identical_for_one_and_two_threads() {
        let items: Vec<f64> = (0..10_000)
            .map(|i| (f64::from(i) * 0.37).sin() * 1e3)
            .collect();
        let f = |x: &f64| {
            let j = Vec6::new(*x, x.cos(), 1.0, -x, 0.5, x * x);
            Some(LinearSystem::from_scalar(
                &j,
                x.sin(),
                1.0 / (1.0 + x.abs()),
            ))
        };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    (
                        reduce_ordered(&items, f),
                        sum_ordered(&items, |x| Some(x.sin())),
                    )
                })
        };
        let (a, sa) = run(1);
        let (b, sb) = run(2);
        assert_eq!(a, b);
        assert_eq!(sa.to_bits(), sb.to_bits());
        assert_eq!(a.inliers, 10_000);
    }

    #[test]
    fn vector_and_scalar_forms_agree() {
        let j = Vec6::new(1.0, 2.0, -1.0, 0.5, 0.0, 3.0);
        let mut j3 = Matrix3x6::zeros();
        j3.set_row(0, &j.transpose());
        let r3 = Vector3::new(0.7, 0.0, 0.0);
        let mut m = nalgebra::Matrix3::zeros();
        m[(0, 0)] = 2.0;
        let a = LinearSystem::from_scalar(&j, 0.7, 2.0);
        let b = LinearSystem::from_vector(&j3, &r3, &m);
        assert!((a.h - b.h).norm() < 1e-12 && (a.b - b.b).norm() < 1e-12);
        assert!((a.error - b.error).abs() < 1e-12);
    }
}
