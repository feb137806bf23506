//! What cellscan ICP's finest stage runs on: the level's clouds, both projected onto their local
//! planes (both noisy, step 4a of `cellscan_icp.md`), or the source alone projected onto wider plane
//! fits (a scan against a noise-free model, step 4b); and the target's border points it may not match.

use crate::cellscan_icp::CellscanParams;
use crate::multi_scale::{Level, Prepared, Pyramid};
use crate::{Denoised, Error};
use std::borrow::Cow;

/// The finest stage's clouds in place of the finest level's.
pub(crate) enum FineClouds<'a> {
    /// The levels' own clouds.
    Level,
    /// Both noisy: both projected (target, source).
    Both(Box<(Cow<'a, Denoised>, Cow<'a, Denoised>)>),
    /// A noise-free target (a model) and a noisy source: the source projected onto the planes of
    /// its [`CellscanParams::model_knn`] nearest neighbours ([`Level::model_fit`]).
    Model(Box<Cow<'a, Prepared>>),
}

impl FineClouds<'_> {
    /// The (target, source) the finest stage runs on, `None` for the levels' own.
    pub fn pair<'b>(&'b self, target: &'b Pyramid) -> Option<(&'b Prepared, &'b Prepared)> {
        match self {
            Self::Level => None,
            Self::Both(b) => Some((&b.0.prepared, &b.1.prepared)),
            Self::Model(s) => target.finest().map(|t| (&t.prepared, s.as_ref().as_ref())),
        }
    }
}

/// The finest stage's clouds from the noise of both finest levels (see
/// [`CellscanParams::denoise_min_noise`] and [`CellscanParams::model_knn`]).
///
/// # Errors
/// [`Error::Cloud`] when a projection fails (no normals, too few points).
pub(crate) fn finest_clouds<'a>(
    target: &'a Pyramid,
    source: &'a Pyramid,
    params: &CellscanParams,
) -> Result<FineClouds<'a>, Error> {
    let (Some(min), Some(t), Some(s)) =
        (params.denoise_min_noise, target.finest(), source.finest())
    else {
        return Ok(FineClouds::Level);
    };
    let k = params.prepare.finest_knn.unwrap_or(params.prepare.knn);
    let v = t.voxel_m.max(s.voxel_m);
    if v <= 0.0 {
        return Ok(FineClouds::Level);
    }
    let of = |l: &'a Level| -> Result<Cow<'a, Denoised>, Error> {
        match &l.denoised {
            Some(d) => Ok(Cow::Borrowed(d)),
            None => Denoised::new(&l.prepared, k).map(Cow::Owned),
        }
    };
    let (tr, sr) = rayon::join(|| of(t), || of(s));
    let (tp, sp) = (tr?, sr?);
    let noisy = |d: &Denoised| d.noise_m > min * v && d.growth < params.denoise_max_growth;
    if noisy(&tp) && noisy(&sp) {
        return Ok(FineClouds::Both(Box::new((tp, sp))));
    }
    // A noise-free target (a CAD model) is left alone: projecting it would shift it by the curvature
    // bias of the plane fit, which the source does not share. A noisy source against it is
    // projected onto wider fits, which average its noise out of its points and normals.
    match params.model_knn {
        Some(km) if tp.noise_m <= min * v && noisy(&sp) => {
            Ok(FineClouds::Model(Box::new(s.model_fit(km)?)))
        }
        _ => Ok(FineClouds::Level),
    }
}

/// At most this fraction of a target may be border for the border test to be used: beyond it the
/// neighbourhoods are too large against the cloud (or too curved) to single out its edges (PCL's
/// sparse bunny: 34 % of its 361 points; simulated depth views and the panel: 3-14 %).
const MAX_BORDER_FRACTION: f64 = 0.25;

/// The target's finest-level border points (one-sidedness above [`CellscanParams::border_ratio`]),
/// from its [`Level::denoised`] analysis when the pyramid has one, else measured once per level; `None` when
/// off, or when more than [`MAX_BORDER_FRACTION`] of the points would be border.
pub(crate) fn target_border(target: &Pyramid, params: &CellscanParams) -> Option<Vec<bool>> {
    let (r, t) = (params.border_ratio?, target.finest()?);
    let k = params.prepare.finest_knn.unwrap_or(params.prepare.knn);
    let mask: Vec<bool> = t
        .one_sidedness(k)
        .iter()
        .map(|&x| f64::from(x) > r)
        .collect();
    let border = mask.iter().filter(|&&b| b).count();
    (border as f64 <= MAX_BORDER_FRACTION * mask.len() as f64).then_some(mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-level pyramid: a 60 × 60 grid with 1 mm spacing, z noise of σ = `amp` (seed `seed`).
    fn grid(amp: f32, seed: u64) -> Pyramid {
        Pyramid {
            levels: vec![Level::new(
                1e-3,
                crate::denoise::tests::noisy_plane(amp, seed),
                None,
            )],
        }
    }

    #[test]
    fn the_noise_of_both_clouds_picks_the_finest_clouds() {
        let (noisy_t, noisy_s, clean) = (grid(5e-4, 1), grid(5e-4, 2), grid(0.0, 3));
        let p = CellscanParams::default();
        let pick = |t: &Pyramid, s: &Pyramid, p: &CellscanParams| match finest_clouds(t, s, p) {
            Ok(FineClouds::Level) => "level",
            Ok(FineClouds::Both(..)) => "both",
            Ok(FineClouds::Model(_)) => "model",
            Err(_) => "error",
        };
        assert_eq!(pick(&noisy_t, &noisy_s, &p), "both");
        assert_eq!(pick(&clean, &noisy_s, &p), "model");
        // A clean source against a noisy target, or two clean clouds: nothing is projected.
        assert_eq!(pick(&noisy_t, &clean, &p), "level");
        assert_eq!(pick(&clean, &grid(0.0, 4), &p), "level");
        let off = CellscanParams {
            model_knn: None,
            ..CellscanParams::default()
        };
        assert_eq!(pick(&clean, &noisy_s, &off), "level");
        let never = CellscanParams {
            denoise_min_noise: None,
            ..CellscanParams::default()
        };
        assert_eq!(pick(&noisy_t, &noisy_s, &never), "level");
        // The model's fits are the source's own points, projected, and kept on the level.
        if let Ok(FineClouds::Model(m)) = finest_clouds(&clean, &noisy_s, &p) {
            assert_eq!(m.cloud.len(), 3600);
            assert!(matches!(*m, Cow::Borrowed(_)));
        }
    }
}
