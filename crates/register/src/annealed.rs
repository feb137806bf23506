//! A factor under a Geman-McClure kernel whose scale anneals with the residuals: cellscan ICP's
//! kernel, `c_k = min(c_{k−1}, max(κ σ_k, floor))` with `σ_k` the MAD of the residuals (as σ).

use crate::clouds::{Clouds, Estimate, Needs};
use crate::correspondence::quantile;
use crate::{Factor, GemanMcClure, LinearSystem, Pair, RobustKernel};

/// A factor under a Geman-McClure kernel whose scale anneals with the residuals (step 4 of cellscan ICP).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Annealed<F> {
    /// The residual.
    pub(crate) factor: F,
    /// The kernel, its scale the current `c`.
    pub(crate) kernel: GemanMcClure,
    /// κ: the scale is κ × the residuals' MAD (as σ).
    pub(crate) kappa: f64,
    /// The scale never goes below this, metres.
    pub(crate) floor_m: f64,
}

impl<F: Factor> Factor for Annealed<F> {
    const NEEDS: Needs = F::NEEDS;

    #[inline]
    fn linearize(&self, c: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<LinearSystem> {
        let sys = self.factor.linearize(c, pair, est)?;
        let r = (2.0 * sys.error).sqrt();
        Some(sys.reweighted(self.kernel.weight(r), self.kernel.rho(r)))
    }

    #[inline]
    fn error(&self, c: &Clouds<'_>, pair: &Pair, est: &Estimate) -> Option<f64> {
        let e = self.factor.error(c, pair, est)?;
        Some(self.kernel.rho((2.0 * e).sqrt()))
    }

    fn update(&mut self, c: &Clouds<'_>, pairs: &[Pair], est: &Estimate) {
        self.factor.update(c, pairs, est);
        if pairs.is_empty() {
            return;
        }
        // The MAD of at most ~4096 residuals, evenly spaced over the pairs (deterministic).
        let stride = pairs.len().div_ceil(4096);
        let r: Vec<f64> = pairs
            .iter()
            .step_by(stride)
            .filter_map(|p| self.factor.error(c, p, est))
            .map(|e| (2.0 * e).sqrt())
            .collect();
        if r.is_empty() {
            return;
        }
        let sigma = 1.4826 * quantile(r, 0.5);
        let c_new = (self.kappa * sigma).max(self.floor_m);
        self.kernel = self.kernel.with_scale(self.kernel.scale().min(c_new));
    }
}
