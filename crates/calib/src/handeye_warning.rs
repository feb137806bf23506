//! Warnings of a hand-eye calibration: problems that do not stop it but make the answer doubtful.

use std::fmt;

/// Something the caller should know about the data or the answer.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// Fewer than 4 stations: X is determined (from 3) but nothing is left over to detect a bad station.
    FewStations {
        /// Usable stations.
        got: usize,
    },
    /// A station was skipped while reading (e.g. its target pose is missing).
    SkippedStation {
        /// The station's name or index in the file.
        station: String,
        /// Why.
        reason: String,
    },
    /// A station repeats an earlier one (same robot and target poses) and was dropped.
    DuplicateStation {
        /// Index of the dropped station (in the input).
        index: usize,
        /// Index of the station it repeats.
        duplicate_of: usize,
    },
    /// The largest rotation between two stations is small: the rotation of X is poorly determined.
    SmallRotation {
        /// The largest rotation angle between two stations' flange poses, degrees.
        max_angle_deg: f64,
    },
    /// The motions' rotation axes are nearly parallel: X's translation along them is poorly determined.
    NearlyParallelAxes {
        /// The spread of the rotation axes, degrees (0 = all parallel).
        spread_deg: f64,
    },
    /// A station's residual is far above the others' (a bad detection or a wrong robot pose).
    OutlierStation {
        /// Index of the station.
        index: usize,
        /// Its normalized residual norm (≈ 2.4 for a typical station).
        score: f64,
        /// Its rotation residual, degrees.
        rotation_deg: f64,
        /// Its translation residual, millimetres.
        translation_mm: f64,
    },
    /// A solver failed on this data (the others ran).
    SolverFailed {
        /// The solver.
        method: &'static str,
        /// Why.
        reason: String,
    },
    /// The solvers disagree by more than the noise explains.
    SolversDisagree {
        /// Largest rotation difference between two solvers' X, degrees.
        rotation_deg: f64,
        /// Largest translation difference, millimetres.
        translation_mm: f64,
    },
    /// The data determine X poorly along one direction: its one-sigma uncertainty there (the
    /// refinement's inverse Hessian) exceeds [`crate::HandEyeParams::weak_sigma`].
    WeakDirection {
        /// One sigma of X's rotation about its worst-determined axis, degrees.
        rotation_deg: f64,
        /// That axis (unit, in the camera frame).
        rotation_axis: [f64; 3],
        /// One sigma of X's translation along its worst-determined direction, millimetres.
        translation_mm: f64,
        /// That direction (unit, in X's left frame: flange for eye-in-hand, base for eye-to-hand).
        translation_axis: [f64; 3],
    },
    /// The refinement stopped at its iteration limit.
    RefinementNotConverged {
        /// Iterations run.
        iterations: u32,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::FewStations { got } => {
                write!(
                    f,
                    "only {got} stations: use at least 3 (better 10+) with varied rotations"
                )
            }
            Warning::SkippedStation { station, reason } => {
                write!(f, "station {station} skipped: {reason}")
            }
            Warning::DuplicateStation {
                index,
                duplicate_of,
            } => write!(f, "station {index} repeats station {duplicate_of}: dropped"),
            Warning::SmallRotation { max_angle_deg } => write!(
                f,
                "the flange rotates by at most {max_angle_deg:.2} deg between stations: X's rotation \
                 is poorly determined (rotate more)"
            ),
            Warning::NearlyParallelAxes { spread_deg } => write!(
                f,
                "the motions' rotation axes spread by only {spread_deg:.2} deg: rotate about \
                 different axes"
            ),
            Warning::OutlierStation {
                index,
                score,
                rotation_deg,
                translation_mm,
            } => write!(
                f,
                "station {index} is an outlier (score {score:.1}; {rotation_deg:.3} deg, \
                 {translation_mm:.2} mm)"
            ),
            Warning::SolverFailed { method, reason } => write!(f, "{method} failed: {reason}"),
            Warning::SolversDisagree {
                rotation_deg,
                translation_mm,
            } => write!(
                f,
                "the solvers disagree by up to {rotation_deg:.3} deg and {translation_mm:.2} mm"
            ),
            Warning::WeakDirection {
                rotation_deg,
                rotation_axis: r,
                translation_mm,
                translation_axis: t,
            } => write!(
                f,
                "X is weakly determined: one sigma {rotation_deg:.3} deg about [{:.2}, {:.2}, {:.2}] \
                 and {translation_mm:.2} mm along [{:.2}, {:.2}, {:.2}] (add stations that rotate \
                 about other axes)",
                r[0], r[1], r[2], t[0], t[1], t[2]
            ),
            Warning::RefinementNotConverged { iterations } => {
                write!(
                    f,
                    "the refinement stopped after {iterations} iterations without converging"
                )
            }
        }
    }
}
