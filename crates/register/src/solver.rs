//! Gauss-Newton and Levenberg-Marquardt on SE(3), with the right perturbation
//! `target_from_source ← target_from_source · exp(δ)` (see [`Factor`](crate::Factor)).

use crate::anderson::Anderson;
use crate::{
    Convergence, Degeneracy, IterationStats, LinearSystem, RegistrationResult, StopReason,
};
use cellscan_geom::{Iso3, Mat6, Vec6, se3_exp, se3_log};

/// What a solver iterates on: re-associate and linearise at a pose, or evaluate the objective with
/// the current correspondences (the inner loop of Levenberg-Marquardt).
pub trait Problem {
    /// Finds correspondences at `target_from_source` and linearises the objective there.
    fn linearize(&mut self, target_from_source: &Iso3) -> LinearSystem;
    /// The objective at `target_from_source` with the correspondences of the last [`Problem::linearize`].
    fn error(&self, target_from_source: &Iso3) -> f64;
    /// The number of source points (the denominator of fitness).
    fn source_len(&self) -> usize;
    /// Root mean square distance of the last correspondences, metres.
    fn rmse_m(&self) -> f64;
    /// Fewer correspondences than this stop the run with [`StopReason::TooFewCorrespondences`].
    fn min_correspondences(&self) -> u32;
    /// The RMS radius of the source cloud, metres (for [`Degeneracy`]).
    fn length_scale_m(&self) -> f64;
    /// The largest step worth taking: `(rotation rad, translation m)`; longer steps are scaled down
    /// (a trust region: a step beyond the correspondence bound leaves the data it was computed from).
    fn max_step(&self) -> (f64, f64) {
        (f64::INFINITY, f64::INFINITY)
    }
}

/// An iterative least-squares solver.
pub trait Solver: Sync {
    /// Minimises `problem` from `init`, until `stop` says so.
    fn solve(
        &self,
        problem: &mut impl Problem,
        init: Iso3,
        stop: &impl Convergence,
    ) -> RegistrationResult;
}

/// Gauss-Newton: `δ = −H⁻¹ b` (Cholesky; a degenerate `H` gets a tiny ridge so the free directions stay put).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GaussNewton;

/// Levenberg-Marquardt: `δ = −(H + λ (diag H + ε))⁻¹ b`, accepted only when the objective decreases
/// (λ / 10), otherwise retried with 10 λ, up to `max_inner` times per iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevenbergMarquardt {
    /// Initial damping λ (relative to the diagonal). Default 1e-4.
    pub init_lambda: f64,
    /// Tries per iteration before the step is given up (the run then counts as converged). Default 10.
    pub max_inner: u32,
    /// Anderson acceleration over this many past steps ([`crate::anderson`]); 0 (the default): none.
    pub anderson_depth: usize,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self {
            init_lambda: 1e-4,
            max_inner: 10,
            anderson_depth: 0,
        }
    }
}

/// Solves `(H + ridge) δ = −b`; `None` when not finite.
fn damped_step(h: &Mat6, b: &Vec6, lambda: f64) -> Option<Vec6> {
    let max_diag = (0..6).map(|i| h[(i, i)]).fold(0.0_f64, f64::max);
    // A ridge of 1e-6 of the largest curvature keeps unconstrained directions (a plane sliding along
    // itself) from taking huge steps out of rounding noise.
    let floor = 1e-6 * max_diag.max(1e-300);
    let mut a = *h;
    for i in 0..6 {
        a[(i, i)] += lambda * (h[(i, i)] + floor) + floor;
    }
    let delta = a
        .cholesky()
        .map(|c| c.solve(&-b))
        .or_else(|| a.lu().solve(&-b))?;
    delta.iter().all(|x| x.is_finite()).then_some(delta)
}

/// Shared bookkeeping of both solvers.
struct Run {
    t: Iso3,
    iterations: u32,
    last: LinearSystem,
    previous_error: Option<f64>,
}

impl Run {
    fn finish(self, problem: &mut impl Problem, stop: StopReason) -> RegistrationResult {
        let Run {
            t,
            iterations,
            mut last,
            ..
        } = self;
        // Converged runs report the last linearisation (its pose is within tolerance of the result);
        // the others are re-evaluated at the returned pose.
        if matches!(stop, StopReason::MaxIterations | StopReason::Diverged) {
            last = problem.linearize(&t);
        }
        let n = problem.source_len().max(1);
        RegistrationResult {
            target_from_source: t,
            stop,
            iterations,
            inliers: last.inliers,
            fitness: f64::from(last.inliers) / n as f64,
            rmse_m: problem.rmse_m(),
            information: last.h,
            degeneracy: Degeneracy::from_information(&last.h, problem.length_scale_m()),
        }
    }
}

/// The rotation angle (rad) and translation length (m) of a twist's transform.
fn step_size(delta: &Vec6) -> (f64, f64) {
    let step = se3_exp(delta);
    (
        delta.fixed_rows::<3>(0).norm(),
        step.translation.vector.norm(),
    )
}

/// Whether `delta` (already clamped) reaches the trust region's bound in rotation or translation.
fn at_trust_limit(delta: &Vec6, (max_rot, max_trans): (f64, f64)) -> bool {
    let near = |x: f64, limit: f64| limit.is_finite() && x >= limit * (1.0 - 1e-9);
    near(delta.fixed_rows::<3>(0).norm(), max_rot)
        || near(delta.fixed_rows::<3>(3).norm(), max_trans)
}

/// `delta` scaled down so that neither its rotation nor its translation exceeds `max_step`.
fn clamp_step(delta: Vec6, (max_rot, max_trans): (f64, f64)) -> Vec6 {
    let rot = delta.fixed_rows::<3>(0).norm();
    let trans = delta.fixed_rows::<3>(3).norm();
    let scale = (max_rot / rot).min(max_trans / trans).min(1.0);
    if scale.is_finite() && scale < 1.0 {
        delta * scale
    } else {
        delta
    }
}

/// How many past poses the cycle test compares with.
const CYCLE_WINDOW: usize = 8;

/// Runs the common loop; `step` returns the accepted update (zero when none improves) or `None`.
/// With `anderson_depth > 0` the pose moves to the Anderson-accelerated point instead of the plain
/// update (the stop test still reads the plain step: it is the fixed-point residual).
fn iterate<P: Problem>(
    problem: &mut P,
    init: Iso3,
    stop: &impl Convergence,
    anderson_depth: usize,
    mut step: impl FnMut(&mut P, &Iso3, &LinearSystem) -> Option<Vec6>,
) -> RegistrationResult {
    let mut anderson =
        (anderson_depth > 0).then(|| Anderson::new(anderson_depth, init, problem.length_scale_m()));
    let mut run = Run {
        t: init,
        iterations: 0,
        last: LinearSystem::default(),
        previous_error: None,
    };
    // The last poses of plain steps and their mean objective per match, to detect a cycle.
    let mut visited: Vec<(Iso3, f64)> = Vec::with_capacity(CYCLE_WINDOW);
    for it in 1..=stop.max_iterations().max(1) {
        run.iterations = it;
        let sys = problem.linearize(&run.t);
        run.last = sys;
        if sys.inliers < problem.min_correspondences() {
            return run.finish(problem, StopReason::TooFewCorrespondences);
        }
        if anderson.as_ref().is_none_or(Anderson::is_over) {
            // Back within tolerance of a pose already visited: the plain iteration is cycling among
            // a few sets of correspondences (each step moves some matches, the next moves them
            // back), so it ends at the best pose of the cycle. (An oscillation that still decays,
            // x_k = (−ρ)^k x_0 with ρ near 1, ends here too, at its best pose so far.)
            let returned = |t: &Iso3| {
                let (rotation_step_rad, translation_step_m) =
                    step_size(&se3_log(&(t.inverse() * run.t)));
                let apart = IterationStats {
                    iteration: 0,
                    rotation_step_rad,
                    translation_step_m,
                    error: sys.error,
                    previous_error: None,
                };
                stop.check(&apart) == Some(StopReason::Converged)
            };
            // Poses of a cycle keep different matches: they compare by the mean objective per match.
            let mean = sys.error / f64::from(sys.inliers.max(1));
            if let Some(k) = visited.iter().position(|(t, _)| returned(t)) {
                let best = visited[k..]
                    .iter()
                    .copied()
                    .chain(std::iter::once((run.t, mean)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map_or(run.t, |(t, _)| t);
                if best != run.t {
                    run.t = best;
                    run.last = problem.linearize(&best);
                }
                return run.finish(problem, StopReason::Converged);
            }
            if visited.len() == CYCLE_WINDOW {
                visited.remove(0);
            }
            visited.push((run.t, mean));
        }
        let Some(delta) = step(problem, &run.t, &sys) else {
            return run.finish(problem, StopReason::Diverged);
        };
        let max_step = problem.max_step();
        let delta = clamp_step(delta, max_step);
        let mut plain = run.t * se3_exp(&delta);
        plain.rotation.renormalize();
        let (rotation_step_rad, translation_step_m) = step_size(&delta);
        let stats = IterationStats {
            iteration: it,
            rotation_step_rad,
            translation_step_m,
            error: sys.error,
            previous_error: run.previous_error,
        };
        run.previous_error = Some(sys.error);
        let reason = stop.check(&stats);
        run.t = match anderson.as_mut() {
            // A converged run ends at its plain update (within tolerance of where it was
            // linearised), never at an extrapolated point.
            _ if reason == Some(StopReason::Converged) => plain,
            // A step cut to the trust region is not a step of the converging map: start afresh.
            Some(a) if at_trust_limit(&delta, max_step) => {
                a.restart();
                plain
            }
            Some(a) => {
                let mut next = a.next(&run.t, &plain);
                let moved = clamp_step(se3_log(&(run.t.inverse() * next)), max_step);
                next = run.t * se3_exp(&moved);
                next.rotation.renormalize();
                next
            }
            None => plain,
        };
        if let Some(reason) = reason {
            return run.finish(problem, reason);
        }
    }
    run.finish(problem, StopReason::MaxIterations)
}

impl Solver for GaussNewton {
    fn solve(
        &self,
        problem: &mut impl Problem,
        init: Iso3,
        stop: &impl Convergence,
    ) -> RegistrationResult {
        iterate(problem, init, stop, 0, |_, _, sys| {
            damped_step(&sys.h, &sys.b, 0.0)
        })
    }
}

impl Solver for LevenbergMarquardt {
    fn solve(
        &self,
        problem: &mut impl Problem,
        init: Iso3,
        stop: &impl Convergence,
    ) -> RegistrationResult {
        let mut lambda = self.init_lambda;
        iterate(
            problem,
            init,
            stop,
            self.anderson_depth,
            |problem, t, sys| {
                for _ in 0..self.max_inner.max(1) {
                    let delta =
                        clamp_step(damped_step(&sys.h, &sys.b, lambda)?, problem.max_step());
                    let candidate = t * se3_exp(&delta);
                    let e = problem.error(&candidate);
                    if e.is_finite() && e <= sys.error {
                        lambda = (lambda / 10.0).max(1e-12);
                        return Some(delta);
                    }
                    lambda *= 10.0;
                }
                // No damped step lowers the objective: we are at a (local) minimum.
                Some(Vec6::zeros())
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DeltaCriteria;
    use cellscan_geom::{Point3, pose_difference};

    /// Point-to-point on fixed, known pairs: both solvers must reach the exact transform.
    struct Fixed {
        src: Vec<Point3>,
        dst: Vec<Point3>,
    }

    impl Problem for Fixed {
        fn linearize(&mut self, t: &Iso3) -> LinearSystem {
            let r = *t.rotation.to_rotation_matrix().matrix();
            self.src
                .iter()
                .zip(&self.dst)
                .map(|(p, y)| {
                    let e = t * p - y;
                    let mut j = nalgebra::Matrix3x6::zeros();
                    j.fixed_view_mut::<3, 3>(0, 0)
                        .copy_from(&(-r * cellscan_geom::hat(&p.coords)));
                    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&r);
                    LinearSystem::from_vector(&j, &e, &nalgebra::Matrix3::identity())
                })
                .sum()
        }
        fn error(&self, t: &Iso3) -> f64 {
            self.src
                .iter()
                .zip(&self.dst)
                .map(|(p, y)| 0.5 * (t * p - y).norm_squared())
                .sum()
        }
        fn source_len(&self) -> usize {
            self.src.len()
        }
        fn rmse_m(&self) -> f64 {
            0.0
        }
        fn min_correspondences(&self) -> u32 {
            3
        }
        fn length_scale_m(&self) -> f64 {
            1.0
        }
    }

    fn problem(truth: &Iso3) -> Fixed {
        let src: Vec<Point3> = (0..30)
            .map(|i| {
                let f = f64::from(i);
                Point3::new((f * 0.9).sin(), (f * 0.4).cos(), (f * 0.13).sin() * 2.0)
            })
            .collect();
        let dst = src.iter().map(|p| truth * p).collect();
        Fixed { src, dst }
    }

    #[test]
    fn both_solvers_converge_to_the_truth() {
        let truth = se3_exp(&Vec6::new(0.5, -0.3, 0.8, 0.2, -1.0, 0.4));
        let stop = DeltaCriteria::default();
        for result in [
            GaussNewton.solve(&mut problem(&truth), Iso3::identity(), &stop),
            LevenbergMarquardt::default().solve(&mut problem(&truth), Iso3::identity(), &stop),
        ] {
            let d = pose_difference(&result.target_from_source, &truth);
            assert!(d.rotation_rad < 1e-9 && d.translation_m < 1e-9, "{d:?}");
            assert_eq!(result.stop, StopReason::Converged);
            assert!(result.iterations < 15, "{}", result.iterations);
            assert_eq!(result.inliers, 30);
        }
        // Starting at the answer converges at once (small_gicp#75).
        let r = GaussNewton.solve(&mut problem(&truth), truth, &stop);
        assert_eq!((r.stop, r.iterations), (StopReason::Converged, 1));
    }

    /// A discrete "association" that flips between three matches as the pose moves: the plain
    /// iteration cycles 0 → 3 → 1 → 0 mm along x and never takes a small step.
    struct Cycling {
        goal: f64,
    }

    impl Problem for Cycling {
        fn linearize(&mut self, t: &Iso3) -> LinearSystem {
            let x = t.translation.x;
            self.goal = if x < 0.5e-3 {
                3e-3
            } else if x > 2e-3 {
                1e-3
            } else {
                0.0
            };
            LinearSystem {
                h: Mat6::identity(),
                b: Vec6::new(0.0, 0.0, 0.0, x - self.goal, 0.0, 0.0),
                error: self.error(t),
                inliers: 10,
            }
        }
        fn error(&self, t: &Iso3) -> f64 {
            // Lowest at the pose that matched 1 mm: the cycle's best.
            0.5 * (t.translation.x - self.goal).powi(2) + (t.translation.x - 1e-3).abs()
        }
        fn source_len(&self) -> usize {
            10
        }
        fn rmse_m(&self) -> f64 {
            0.0
        }
        fn min_correspondences(&self) -> u32 {
            3
        }
        fn length_scale_m(&self) -> f64 {
            1.0
        }
    }

    #[test]
    fn a_cycling_iteration_stops_at_the_best_pose_of_its_cycle() {
        let stop = DeltaCriteria::default();
        let r = GaussNewton.solve(&mut Cycling { goal: 0.0 }, Iso3::identity(), &stop);
        assert_eq!(r.stop, StopReason::Converged);
        assert!(r.iterations <= 5, "{} iterations", r.iterations);
        // Poses visited: 0, 3, 1 mm, then 0 again; the best objective is at 1 mm.
        assert!(
            (r.target_from_source.translation.x - 1e-3).abs() < 1e-8,
            "{:?}",
            r.target_from_source
        );
    }
}
