//! Principal component analysis of a neighbourhood, shared by normals and covariances.

use crate::eigen3::{Eigen3, symmetric_eigen3};
use cellscan_cloud::Neighbor;
use cellscan_geom::{Point3f, Vec3f};
use nalgebra::{Matrix3, Vector3};

/// `λ1 <= COLLINEAR_RATIO · λ2` flags a neighbourhood as collinear: the spread across the line is below
/// 0.1 % of the spread along it, so the normal's rotation about the line is not determined.
pub(crate) const COLLINEAR_RATIO: f64 = 1e-6;

/// How a neighbourhood looks to PCA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shape {
    /// At least three points spread in two or three directions.
    Regular,
    /// Points on a line (`λ1 <= COLLINEAR_RATIO · λ2`): the normal is one of many.
    Collinear,
    /// Fewer than three points, or all at one place: no normal.
    Degenerate,
}

/// The covariance of a neighbourhood and its eigen-decomposition.
pub(crate) struct LocalPca {
    /// The neighbourhood's centroid `c`, metres.
    pub centroid: Vector3<f64>,
    /// Population covariance `Σ (p - c)(p - c)ᵀ / n`, m².
    pub covariance: Matrix3<f64>,
    /// Its eigenvalues (ascending) and eigenvectors.
    pub eigen: Eigen3,
    /// Whether a normal is defined.
    pub shape: Shape,
}

/// PCA of the points `neighbors` index into. Sums are `f64` around the query point, which is
/// in the neighbourhood or near it, so the sums stay small and cancellation is avoided.
pub(crate) fn local_pca(points: &[Point3f], query: &Point3f, neighbors: &[Neighbor]) -> LocalPca {
    let q = query.coords.cast::<f64>();
    let mut sum = Vector3::<f64>::zeros();
    let mut sum_sq = Matrix3::<f64>::zeros();
    for nb in neighbors {
        let d = points[nb.index as usize].coords.cast::<f64>() - q;
        sum += d;
        // Upper triangle only; mirrored below.
        sum_sq[(0, 0)] += d.x * d.x;
        sum_sq[(0, 1)] += d.x * d.y;
        sum_sq[(0, 2)] += d.x * d.z;
        sum_sq[(1, 1)] += d.y * d.y;
        sum_sq[(1, 2)] += d.y * d.z;
        sum_sq[(2, 2)] += d.z * d.z;
    }
    let n = neighbors.len().max(1) as f64;
    let mean = sum / n;
    let mut cov = sum_sq / n - mean * mean.transpose();
    cov[(1, 0)] = cov[(0, 1)];
    cov[(2, 0)] = cov[(0, 2)];
    cov[(2, 1)] = cov[(1, 2)];
    let eigen = symmetric_eigen3(&cov);
    let [_, l1, l2] = eigen.values;
    let shape = if neighbors.len() < 3 || l2 <= 0.0 {
        Shape::Degenerate
    } else if l1 <= COLLINEAR_RATIO * l2 {
        Shape::Collinear
    } else {
        Shape::Regular
    };
    LocalPca {
        centroid: q + mean,
        covariance: cov,
        eigen,
        shape,
    }
}

/// The normal of a neighbourhood (the smallest eigenvector) and its surface variation
/// `λ0 / (λ0 + λ1 + λ2)` (Pauly et al. 2002), 0 for a degenerate one.
pub(crate) fn normal_and_curvature(pca: &LocalPca) -> (Vec3f, f32) {
    let [l0, l1, l2] = pca.eigen.values;
    let trace = l0.max(0.0) + l1 + l2;
    let curvature = if trace > 0.0 {
        (l0.max(0.0) / trace) as f32
    } else {
        0.0
    };
    (pca.eigen.vectors[0].cast::<f32>(), curvature)
}
