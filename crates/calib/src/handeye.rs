//! The whole hand-eye calibration: validate the stations, check the motions, run the closed-form
//! solvers, refine the best of them, and measure the answer's quality.

use crate::error::CalibError;
use crate::handeye_degeneracy::{DegeneracyParams, check_motions};
use crate::handeye_method::Method;
use crate::handeye_noise::Noise;
use crate::handeye_quality::{
    PairResidual, Spread, StationResidual, Uncertainty, hessian_uncertainty, pair_residuals,
    sample_uncertainty, spread, station_residuals,
};
use crate::handeye_refine::{RefineParams, Refined, median, refine, station_error};
use crate::handeye_warning::Warning;
use crate::motion::Chain;
use crate::rng::Rng;
use crate::station::{HandEye, Mount, Station};
use cellscan_geom::{Iso3, pose_difference};

/// Parameters of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct HandEyeParams {
    /// The closed-form solvers to run; default all of [`Method::ALL`]. The one whose answer fits the
    /// stations best (robust station cost) seeds the refinement.
    pub methods: Vec<Method>,
    /// The refinement; `None` keeps the best closed-form answer. Default `Some(RefineParams::default())`.
    pub refine: Option<RefineParams>,
    /// Degeneracy thresholds.
    pub degeneracy: DegeneracyParams,
    /// A station whose score (studentized normalized residual, [`StationResidual::score`]) exceeds
    /// this is reported as an outlier; default 5.0 (a 6-D standard normal's norm exceeds 4.75 with
    /// probability 0.1 %).
    pub outlier_score: f64,
    /// One-sigma uncertainties of X (rotation degrees, translation millimetres) above which
    /// [`Warning::WeakDirection`] names the worst-determined direction; default (0.2, 1.0).
    pub weak_sigma: (f64, f64),
    /// Bootstrap resamples over stations for the uncertainty of X; 0 (default) skips it.
    pub bootstrap_samples: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
}

impl Default for HandEyeParams {
    fn default() -> Self {
        HandEyeParams {
            methods: Method::ALL.to_vec(),
            refine: Some(RefineParams::default()),
            degeneracy: DegeneracyParams::default(),
            outlier_score: 5.0,
            weak_sigma: (0.2, 1.0),
            bootstrap_samples: 0,
            seed: 0,
        }
    }
}

/// One closed-form solver's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The solver.
    pub method: Method,
    /// Its answer.
    pub hand_eye: HandEye,
}

/// The answer of [`calibrate`] and how good it is.
#[derive(Debug, Clone, PartialEq)]
pub struct HandEyeReport {
    /// The final answer (refined unless the refinement was turned off).
    pub hand_eye: HandEye,
    /// The solver whose answer seeded the refinement (or is the answer).
    pub method: Method,
    /// The refinement's details, when it ran.
    pub refined: Option<Refined>,
    /// Every closed-form solver's answer that succeeded, in the order of `params.methods`.
    pub solutions: Vec<Solution>,
    /// Per-station residuals at the final answer (input indices).
    pub stations: Vec<StationResidual>,
    /// Per-pair `A x` vs `x B` discrepancies at the final answer.
    pub pairs: Vec<PairResidual>,
    /// The largest disagreement between the closed-form solvers (`None` with fewer than 2).
    pub solver_spread: Option<Spread>,
    /// Uncertainty of X from the refinement's inverse Hessian.
    pub uncertainty: Option<Uncertainty>,
    /// Uncertainty of X from the bootstrap over stations (when asked for).
    pub bootstrap: Option<Uncertainty>,
    /// Everything doubtful about the data or the answer.
    pub warnings: Vec<Warning>,
}

/// Calibrates the camera of `mount` from `stations` (see [`Station`] for the frames).
///
/// Stations that repeat an earlier one are dropped with a warning. Results and residuals are in metres
/// and radians.
///
/// # Errors
/// [`CalibError::NotRigid`] for a non-finite or non-unit pose, [`CalibError::TooFewStations`] below 2
/// distinct stations, [`CalibError::Degenerate`] when the motions cannot determine X, and
/// [`CalibError::SolverFailed`] when every solver fails.
///
/// ```
/// use cellscan_calib::{HandEyeParams, Mount, Station, calibrate};
/// use cellscan_geom::{Iso3, Vec3};
/// let flange_from_camera = Iso3::new(Vec3::new(0.0, 0.05, 0.1), Vec3::new(0.1, 0.0, 0.2));
/// let base_from_target = Iso3::translation(0.6, 0.0, 0.0);
/// let stations: Vec<Station> = [[0.3, 0.1, 0.0], [-0.2, 0.3, 0.5], [0.1, -0.4, 1.0], [0.5, 0.2, -0.7]]
///     .iter()
///     .map(|w| {
///         let base_from_flange = Iso3::new(Vec3::new(0.4, 0.1, 0.5), Vec3::new(w[0], w[1], w[2]));
///         let camera_from_target = (base_from_flange * flange_from_camera).inverse() * base_from_target;
///         Station { base_from_flange, camera_from_target }
///     })
///     .collect();
/// let report = calibrate(&stations, Mount::EyeInHand, &HandEyeParams::default())?;
/// let x = report.hand_eye.camera_transform();
/// assert!((x.translation.vector - flange_from_camera.translation.vector).norm() < 1e-6);
/// # Ok::<(), cellscan_calib::CalibError>(())
/// ```
pub fn calibrate(
    stations: &[Station],
    mount: Mount,
    params: &HandEyeParams,
) -> Result<HandEyeReport, CalibError> {
    let mut warnings = Vec::new();
    let kept = distinct_stations(stations, &mut warnings)?;
    if kept.len() < 2 {
        return Err(CalibError::TooFewStations {
            needed: 2,
            got: kept.len(),
        });
    }
    if kept.len() < 4 {
        warnings.push(Warning::FewStations { got: kept.len() });
    }
    let subset: Vec<Station> = kept.iter().map(|&i| stations[i]).collect();
    let chain = Chain::new(mount, &subset);
    check_motions(&chain.all_pairs(), &params.degeneracy, &mut warnings)?;

    let mut solved: Vec<(Method, Iso3, Iso3)> = Vec::new();
    let mut last_error = None;
    for &method in &params.methods {
        match method.solve(&chain) {
            Ok((x, y)) if is_finite(&x) && is_finite(&y) => solved.push((method, x, y)),
            Ok(_) => warnings.push(Warning::SolverFailed {
                method: method.name(),
                reason: "non-finite answer".into(),
            }),
            Err(e @ CalibError::Degenerate { .. }) => return Err(e),
            Err(e) => {
                warnings.push(Warning::SolverFailed {
                    method: method.name(),
                    reason: e.to_string(),
                });
                last_error = Some(e);
            }
        }
    }
    // The seed: the answer with the smallest robust station cost (a failed-looking solver never wins).
    let kernel = params.refine.map(|r| r.kernel);
    let sigma = robust_sigmas(&chain, solved.iter().map(|s| (s.1, s.2)));
    let best = solved
        .iter()
        .map(|&(m, x, y)| (station_cost(&chain, &x, &y, sigma, kernel), m, x, y))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, method, x0, y0)) = best else {
        return Err(last_error.unwrap_or(CalibError::SolverFailed {
            method: "all",
            reason: "no solver was asked for".into(),
        }));
    };
    let solver_spread = spread(&solved.iter().map(|s| s.1).collect::<Vec<_>>());

    let refined = params.refine.map(|p| refine(&chain, x0, y0, &p));
    let (x, y) = refined.as_ref().map_or((x0, y0), |r| (r.x, r.y));
    if let Some(r) = &refined
        && !r.converged
    {
        warnings.push(Warning::RefinementNotConverged {
            iterations: r.iterations,
        });
    }
    let noise_estimated = params
        .refine
        .is_none_or(|r| r.rotation_sigma_rad.zip(r.translation_sigma_m).is_none());
    let final_noise = refined
        .as_ref()
        .map_or(Noise::isotropic(sigma), |r| r.noise.clone());
    let final_sigma = (
        final_noise.rotation_sigma_rad(),
        final_noise.translation_sigma_m(),
    );
    let residuals = station_residuals(
        &chain,
        &kept,
        &x,
        &y,
        &final_noise,
        refined.as_ref().map(|r| r.weights.as_slice()),
        noise_estimated,
    );
    if chain.len() >= 4 {
        for s in residuals.iter().filter(|s| s.score > params.outlier_score) {
            warnings.push(Warning::OutlierStation {
                index: s.index,
                score: s.score,
                rotation_deg: s.rotation_rad.to_degrees(),
                translation_mm: s.translation_m * 1e3,
            });
        }
    }
    if let Some(s) = solver_spread {
        // Disagreement beyond ~10 σ of one station is more than noise.
        if s.rotation_rad > 10.0 * final_sigma.0 + 1e-3
            || s.translation_m > 10.0 * final_sigma.1 + 1e-3
        {
            warnings.push(Warning::SolversDisagree {
                rotation_deg: s.rotation_rad.to_degrees(),
                translation_mm: s.translation_m * 1e3,
            });
        }
    }
    if let Some(w) = refined
        .as_ref()
        .and_then(|r| weak_direction(r, params.weak_sigma))
    {
        warnings.push(w);
    }
    let bootstrap = if params.bootstrap_samples > 0 {
        bootstrap(&chain, &x, method, params)
    } else {
        None
    };
    Ok(HandEyeReport {
        hand_eye: HandEye::from_chain(mount, x, y),
        method,
        uncertainty: refined.as_ref().and_then(hessian_uncertainty),
        refined,
        solutions: solved
            .iter()
            .map(|&(m, x, y)| Solution {
                method: m,
                hand_eye: HandEye::from_chain(mount, x, y),
            })
            .collect(),
        pairs: pair_residuals(&chain, &kept, &x),
        stations: residuals,
        solver_spread,
        bootstrap,
        warnings,
    })
}

/// [`Warning::WeakDirection`] when X's largest one-sigma rotation or translation (the principal axes of
/// the refinement's covariance) exceeds `limit` (degrees, millimetres).
fn weak_direction(refined: &Refined, limit: (f64, f64)) -> Option<Warning> {
    let (cov_r, cov_t) = refined.x_covariance()?;
    let principal = |m: cellscan_geom::Mat3| {
        let e = m.symmetric_eigen();
        let k = e.eigenvalues.imax();
        let v = e.eigenvectors.column(k);
        (e.eigenvalues[k].max(0.0).sqrt(), [v[0], v[1], v[2]])
    };
    let (rot, rot_axis) = principal(cov_r);
    let (tra, tra_axis) = principal(cov_t);
    (rot.to_degrees() > limit.0 || tra * 1e3 > limit.1).then_some(Warning::WeakDirection {
        rotation_deg: rot.to_degrees(),
        rotation_axis: rot_axis,
        translation_mm: tra * 1e3,
        translation_axis: tra_axis,
    })
}

/// Indices of the stations that do not repeat an earlier one; errors on non-rigid poses.
fn distinct_stations(
    stations: &[Station],
    warnings: &mut Vec<Warning>,
) -> Result<Vec<usize>, CalibError> {
    let mut kept: Vec<usize> = Vec::with_capacity(stations.len());
    for (i, s) in stations.iter().enumerate() {
        for (field, pose) in [
            ("base_from_flange", &s.base_from_flange),
            ("camera_from_target", &s.camera_from_target),
        ] {
            let norm = pose.rotation.coords.norm();
            if !is_finite(pose) || (norm - 1.0).abs() > 1e-6 {
                return Err(CalibError::NotRigid {
                    station: i,
                    field,
                    reason: format!(
                        "non-finite entries or a rotation quaternion of norm {norm} (must be 1)"
                    ),
                });
            }
        }
        let same = |a: &Iso3, b: &Iso3| {
            let d = pose_difference(a, b);
            d.rotation_rad < 1e-9 && d.translation_m < 1e-9
        };
        match kept.iter().find(|&&k| {
            same(&stations[k].base_from_flange, &s.base_from_flange)
                && same(&stations[k].camera_from_target, &s.camera_from_target)
        }) {
            Some(&k) => warnings.push(Warning::DuplicateStation {
                index: i,
                duplicate_of: k,
            }),
            None => kept.push(i),
        }
    }
    Ok(kept)
}

fn is_finite(p: &Iso3) -> bool {
    p.translation.vector.iter().all(|v| v.is_finite())
        && p.rotation.coords.iter().all(|v| v.is_finite())
}

/// σ_R, σ_t from the median residual norms of the best of several candidate answers.
fn robust_sigmas(chain: &Chain, candidates: impl Iterator<Item = (Iso3, Iso3)>) -> (f64, f64) {
    let mut best = (f64::INFINITY, f64::INFINITY);
    for (x, y) in candidates {
        let mut r: Vec<f64> = (0..chain.len())
            .map(|i| station_error(chain, i, &x, &y).0.norm())
            .collect();
        let mut t: Vec<f64> = (0..chain.len())
            .map(|i| station_error(chain, i, &x, &y).1.norm())
            .collect();
        best.0 = best.0.min(median(&mut r).max(1e-9));
        best.1 = best.1.min(median(&mut t).max(1e-9));
    }
    best
}

/// The robust station cost of (x, y) at noise σ.
fn station_cost(
    chain: &Chain,
    x: &Iso3,
    y: &Iso3,
    sigma: (f64, f64),
    kernel: Option<crate::handeye_refine::Kernel>,
) -> f64 {
    (0..chain.len())
        .map(|i| {
            let (r, t) = station_error(chain, i, x, y);
            let s2 = (r / sigma.0).norm_squared() + (t / sigma.1).norm_squared();
            s2 * kernel.map_or(1.0, |k| k.weight(s2.sqrt()))
        })
        .sum()
}

/// Resamples the stations with replacement, solves and refines each, and measures the spread of X.
fn bootstrap(
    chain: &Chain,
    centre: &Iso3,
    method: Method,
    params: &HandEyeParams,
) -> Option<Uncertainty> {
    let mut rng = Rng::new(params.seed);
    let n = chain.len();
    let mut xs = Vec::with_capacity(params.bootstrap_samples);
    for _ in 0..params.bootstrap_samples {
        let idx: Vec<usize> = (0..n).map(|_| rng.below(n)).collect();
        let sample = chain.subset(&idx);
        let Ok((x0, y0)) = method.solve(&sample) else {
            continue;
        };
        let x = match params.refine {
            Some(p) => refine(&sample, x0, y0, &p).x,
            None => x0,
        };
        if is_finite(&x) {
            xs.push(x);
        }
    }
    sample_uncertainty(centre, &xs)
}
