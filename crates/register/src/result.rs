//! What a registration returns: the transform, why it stopped, how well it fits, and which directions
//! the data left unconstrained.

use crate::StopReason;
use cellscan_geom::{Iso3, Mat6, Vec6};

/// The result of one registration.
#[derive(Debug, Clone, PartialEq)]
pub struct RegistrationResult {
    /// The estimate: maps source points into the target frame.
    pub target_from_source: Iso3,
    /// Why it stopped.
    pub stop: StopReason,
    /// Iterations run (linearisations of the objective), summed over stages for multi-scale runs.
    pub iterations: u32,
    /// Correspondences used at the final pose (after the distance bound, mutual, normal and trimming filters).
    pub inliers: u32,
    /// `inliers / source points` (the *source* cloud's size, that of the finest stage), in [0, 1];
    /// cellscan ICP also counts the source points it matched to the target's border and left out.
    pub fitness: f64,
    /// Root mean square distance between the inlier pairs at the final pose, metres.
    pub rmse_m: f64,
    /// The 6x6 information matrix `H = Σ Jᵀ W J` of the final objective over `[ω; v]` (right
    /// perturbation, rotation first; units 1/rad² · objective and 1/m² · objective).
    pub information: Mat6,
    /// Which directions the final objective constrains weakly.
    pub degeneracy: Degeneracy,
}

impl RegistrationResult {
    /// Whether the run stopped because it converged.
    pub fn converged(&self) -> bool {
        self.stop == StopReason::Converged
    }
}

/// The eigen-decomposition of the information matrix made unit-consistent: the rotation block is
/// scaled by the source cloud's RMS radius `L` (so a rotation `ω` counts as the displacement `L ω`).
/// A direction is *unconstrained* when its eigenvalue is below `1e-3` times the largest: a flat panel
/// leaves the two in-plane translations and the rotation about its normal unconstrained under point-to-plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Degeneracy {
    /// Eigenvalues of the scaled information matrix, ascending.
    pub eigenvalues: [f64; 6],
    /// The unit eigenvectors over `[L ω; v]` of the unconstrained directions, weakest first.
    pub unconstrained: Vec<Vec6>,
    /// The length `L` used to scale rotations, metres.
    pub length_scale_m: f64,
}

/// Relative eigenvalue below which a direction counts as unconstrained.
pub const DEGENERATE_RATIO: f64 = 1e-3;

impl Degeneracy {
    /// Analyses `information` with rotations scaled by `length_scale_m`.
    pub fn from_information(information: &Mat6, length_scale_m: f64) -> Self {
        let l = if length_scale_m.is_finite() && length_scale_m > 0.0 {
            length_scale_m
        } else {
            1.0
        };
        let s = Vec6::new(1.0 / l, 1.0 / l, 1.0 / l, 1.0, 1.0, 1.0);
        let scaled = Mat6::from_fn(|i, j| information[(i, j)] * s[i] * s[j]);
        if !scaled.iter().all(|x| x.is_finite()) {
            return Self {
                eigenvalues: [0.0; 6],
                unconstrained: Vec::new(),
                length_scale_m: l,
            };
        }
        let eig = scaled.symmetric_eigen();
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let eigenvalues = order
            .iter()
            .map(|&i| eig.eigenvalues[i])
            .collect::<Vec<_>>();
        let largest = eigenvalues[5].max(0.0);
        let unconstrained = order
            .iter()
            .filter(|&&i| eig.eigenvalues[i] <= DEGENERATE_RATIO * largest)
            .map(|&i| eig.eigenvectors.column(i).into_owned())
            .collect();
        Self {
            eigenvalues: [
                eigenvalues[0],
                eigenvalues[1],
                eigenvalues[2],
                eigenvalues[3],
                eigenvalues[4],
                eigenvalues[5],
            ],
            unconstrained,
            length_scale_m: l,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_leaves_three_directions_free() {
        // Point-to-plane on z = 0: rows [y, -x, 0, 0, 0, 1]: constrains ωx, ωy and z only.
        let mut h = Mat6::zeros();
        for &(x, y) in &[(1.0, 0.0), (0.0, 1.0), (-1.0, 0.5), (0.3, -0.7)] {
            let j = Vec6::new(y, -x, 0.0, 0.0, 0.0, 1.0);
            h += j * j.transpose();
        }
        let d = Degeneracy::from_information(&h, 1.0);
        assert_eq!(d.unconstrained.len(), 3);
        for v in &d.unconstrained {
            assert!(
                v[0].abs() < 1e-9 && v[1].abs() < 1e-9 && v[5].abs() < 1e-9,
                "{v}"
            );
        }
        assert!(d.eigenvalues.windows(2).all(|w| w[0] <= w[1]));
    }
}
