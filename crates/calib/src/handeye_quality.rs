//! How good a hand-eye answer is: residuals per station and per motion pair, the spread between
//! solvers, outlier stations and the uncertainty of X (inverse Hessian, optionally a bootstrap).

use crate::handeye_lm::station_scores;
use crate::handeye_noise::Noise;
use crate::handeye_refine::Refined;
use crate::motion::Chain;
use cellscan_geom::{Iso3, Vec3, pose_difference, se3_log};

/// The residual of one station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationResidual {
    /// The station's index in the input.
    pub index: usize,
    /// Angle between this station's `y_i = hand_i x eye_i` and the answer's `y`, radians. Eye-in-hand:
    /// how far this station's `base_from_target` is from the common one.
    pub rotation_rad: f64,
    /// Distance between `y_i`'s and `y`'s translations, metres (in `y`'s left frame: base for eye-in-hand).
    pub translation_m: f64,
    /// The residual normalized by the noise (the refinement's covariance, camera frame) and
    /// studentized by the station's leverage; ≈ 2.4 is typical, as the norm of a 6-D standard normal.
    pub score: f64,
    /// The weight the refinement gave the station (0 when rejected as an outlier; 1 when not refined).
    pub weight: f64,
}

/// The `A x` vs `x B` discrepancy of one motion pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairResidual {
    /// Input index of station i.
    pub from: usize,
    /// Input index of station j.
    pub to: usize,
    /// Angle between `A x` and `x B`, radians.
    pub rotation_rad: f64,
    /// Distance between their translations, metres.
    pub translation_m: f64,
}

/// One-sigma uncertainty of a transform, per axis, in the frame of its right side (X's camera frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertainty {
    /// Standard deviation of the rotation about each axis, radians.
    pub rotation_std_rad: Vec3,
    /// Standard deviation of the translation along each axis of the left frame (flange for eye-in-hand), metres.
    pub translation_std_m: Vec3,
}

/// Largest disagreement between two of a set of solutions for X.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Largest rotation difference, radians.
    pub rotation_rad: f64,
    /// Largest translation difference, metres.
    pub translation_m: f64,
}

/// The residual of every station at (x, y), with scores under `noise` and weights.
pub(crate) fn station_residuals(
    chain: &Chain,
    input_index: &[usize],
    x: &Iso3,
    y: &Iso3,
    noise: &Noise,
    weights: Option<&[f64]>,
    noise_estimated: bool,
) -> Vec<StationResidual> {
    let keep: Vec<bool> = (0..chain.len())
        .map(|i| weights.is_none_or(|w| w[i] > 0.0))
        .collect();
    let scores = station_scores(chain, x, y, noise, &keep, noise_estimated);
    (0..chain.len())
        .map(|i| {
            let d = pose_difference(&chain.y_at(i, x), y);
            let score = scores[i];
            StationResidual {
                index: input_index[i],
                rotation_rad: d.rotation_rad,
                translation_m: d.translation_m,
                score,
                weight: weights.map_or(1.0, |w| w[i]),
            }
        })
        .collect()
}

/// `A x` vs `x B` for every pair `i < j`.
pub(crate) fn pair_residuals(chain: &Chain, input_index: &[usize], x: &Iso3) -> Vec<PairResidual> {
    chain
        .all_pairs()
        .iter()
        .map(|m| {
            let d = pose_difference(&(m.a * x), &(x * m.b));
            PairResidual {
                from: input_index[m.from],
                to: input_index[m.to],
                rotation_rad: d.rotation_rad,
                translation_m: d.translation_m,
            }
        })
        .collect()
}

/// The uncertainty of x from the refinement's covariance (`None` if it was singular).
pub(crate) fn hessian_uncertainty(refined: &Refined) -> Option<Uncertainty> {
    let (cov_r, cov_t) = refined.x_covariance()?;
    let std = |c: cellscan_geom::Mat3| c.diagonal().map(|v| v.max(0.0).sqrt());
    Some(Uncertainty {
        rotation_std_rad: std(cov_r),
        translation_std_m: std(cov_t),
    })
}

/// The per-axis standard deviation of the samples `xs` around `centre` (rotation in the right frame,
/// translation in the left frame), as the bootstrap uses.
pub(crate) fn sample_uncertainty(centre: &Iso3, xs: &[Iso3]) -> Option<Uncertainty> {
    if xs.len() < 2 {
        return None;
    }
    let mut rot = Vec3::zeros();
    let mut tra = Vec3::zeros();
    for x in xs {
        let w = se3_log(&(centre.inverse() * x));
        rot += Vec3::new(w[0] * w[0], w[1] * w[1], w[2] * w[2]);
        let dt = x.translation.vector - centre.translation.vector;
        tra += dt.component_mul(&dt);
    }
    let n = (xs.len() - 1) as f64;
    Some(Uncertainty {
        rotation_std_rad: (rot / n).map(f64::sqrt),
        translation_std_m: (tra / n).map(f64::sqrt),
    })
}

/// The largest pairwise difference between the transforms `xs`.
pub(crate) fn spread(xs: &[Iso3]) -> Option<Spread> {
    if xs.len() < 2 {
        return None;
    }
    let mut s = Spread {
        rotation_rad: 0.0,
        translation_m: 0.0,
    };
    for (i, a) in xs.iter().enumerate() {
        for b in &xs[i + 1..] {
            let d = pose_difference(a, b);
            s.rotation_rad = s.rotation_rad.max(d.rotation_rad);
            s.translation_m = s.translation_m.max(d.translation_m);
        }
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_the_largest_pairwise_difference() {
        let a = Iso3::translation(0.0, 0.0, 0.0);
        let b = Iso3::translation(0.003, 0.0, 0.0);
        let c = Iso3::new(Vec3::new(-0.001, 0.0, 0.0), Vec3::new(0.0, 0.01, 0.0));
        let s = spread(&[a, b, c]).unwrap();
        assert!((s.translation_m - 0.004).abs() < 1e-12);
        assert!((s.rotation_rad - 0.01).abs() < 1e-12);
        assert!(spread(&[a]).is_none());
    }
}
