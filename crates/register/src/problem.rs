//! The ICP problem: associate at the current estimate, then sum the factor over the pairs.

use crate::clearance::Clearance;
use crate::clouds::{Clouds, Estimate};
use crate::correspondence::{CorrespondenceParams, CorrespondenceSearch, associate_with};
use crate::linear_system::{reduce_ordered, sum_ordered};
use crate::{Factor, LinearSystem, Pair, Problem};
use cellscan_geom::Iso3;

/// ICP on two clouds: [`Problem::linearize`] re-associates (radius-bounded, on the caller's index) and
/// sums `factor` over the pairs in a fixed order.
pub struct IcpProblem<'a, S, Q, F> {
    /// The clouds.
    pub clouds: Clouds<'a>,
    /// Index over the target cloud.
    pub target_search: &'a S,
    /// Index over the source cloud, for the mutual check.
    pub source_search: Option<&'a Q>,
    /// The residual.
    pub factor: F,
    /// Association parameters.
    pub correspondences: CorrespondenceParams,
    /// Minimum number of pairs to take a step.
    pub min_correspondences: u32,
    /// Target points that may not be matched (`true`: a pair ending there is dropped; cellscan ICP's
    /// border points). Default `None`.
    pub excluded_targets: Option<&'a [bool]>,
    pairs: Vec<Pair>,
    /// How far the unmatched source points are from the target, so they are not searched again
    /// while they cannot have come within the bound (`clearance.rs`).
    clearance: Clearance,
    dropped: u32,
    length_scale_m: f64,
}

impl<'a, S: CorrespondenceSearch, Q: CorrespondenceSearch, F: Factor> IcpProblem<'a, S, Q, F> {
    /// A problem over `clouds`; nothing is searched until the first [`Problem::linearize`].
    pub fn new(
        clouds: Clouds<'a>,
        target_search: &'a S,
        source_search: Option<&'a Q>,
        factor: F,
        correspondences: CorrespondenceParams,
    ) -> Self {
        let n = clouds.source.len().max(1) as f64;
        let c = clouds
            .source
            .positions
            .iter()
            .fold(nalgebra::Vector3::zeros(), |a, p| {
                a + p.coords.cast::<f64>()
            })
            / n;
        let var = clouds
            .source
            .positions
            .iter()
            .map(|p| (p.coords.cast::<f64>() - c).norm_squared())
            .sum::<f64>()
            / n;
        Self {
            clouds,
            target_search,
            source_search,
            factor,
            correspondences,
            min_correspondences: 6,
            excluded_targets: None,
            pairs: Vec::new(),
            clearance: Clearance::new(clouds.source.len()),
            dropped: 0,
            length_scale_m: var.sqrt(),
        }
    }

    /// The correspondences of the last linearisation.
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// The pairs the last linearisation found but dropped as [`IcpProblem::excluded_targets`].
    pub fn dropped(&self) -> u32 {
        self.dropped
    }
}

impl<S: CorrespondenceSearch, Q: CorrespondenceSearch, F: Factor> Problem
    for IcpProblem<'_, S, Q, F>
{
    fn linearize(&mut self, target_from_source: &Iso3) -> LinearSystem {
        let est = Estimate::new(*target_from_source);
        self.pairs = associate_with(
            &self.clouds,
            self.target_search,
            self.source_search,
            &self.correspondences,
            &est,
            Some(&mut self.clearance),
        );
        if let Some(excluded) = self.excluded_targets {
            let before = self.pairs.len();
            self.pairs
                .retain(|p| !excluded.get(p.target as usize).copied().unwrap_or(false));
            self.dropped = (before - self.pairs.len()) as u32;
        }
        self.factor.update(&self.clouds, &self.pairs, &est);
        let (clouds, factor) = (&self.clouds, &self.factor);
        reduce_ordered(&self.pairs, |pair| factor.linearize(clouds, pair, &est))
    }

    fn error(&self, target_from_source: &Iso3) -> f64 {
        let est = Estimate::new(*target_from_source);
        let (clouds, factor) = (&self.clouds, &self.factor);
        sum_ordered(&self.pairs, |pair| factor.error(clouds, pair, &est))
    }

    fn source_len(&self) -> usize {
        self.clouds.source.len()
    }

    fn rmse_m(&self) -> f64 {
        if self.pairs.is_empty() {
            return 0.0;
        }
        (self.pairs.iter().map(|p| p.dist_sq).sum::<f64>() / self.pairs.len() as f64).sqrt()
    }

    fn min_correspondences(&self) -> u32 {
        self.min_correspondences
    }

    fn length_scale_m(&self) -> f64 {
        self.length_scale_m
    }

    fn max_step(&self) -> (f64, f64) {
        let d = self.correspondences.max_dist_m;
        (d / self.length_scale_m.max(d), d)
    }
}
