//! Errors of cellscan-recon: each names the view-set file and field, or the view, it comes from.

use crate::GraphError;
use std::path::PathBuf;

/// What can go wrong in a reconstruction.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The view-set file could not be read (missing, over the text-file cap, not UTF-8).
    #[error("{cause}")]
    Read {
        /// The view-set file.
        file: PathBuf,
        /// The reader's error: it names the file and says what is wrong (kept out of the error
        /// chain so that the message is printed once).
        cause: cellscan_io::Error,
    },
    /// The view-set file does not parse (JSON or TOML syntax, an unknown or mistyped field).
    #[error("{}: {message}", file.display())]
    Syntax {
        /// The view-set file.
        file: PathBuf,
        /// The parser's message, with its line and column.
        message: String,
    },
    /// A field of the view-set file is missing or wrong.
    #[error("{}: {field}: {reason}", file.display())]
    Field {
        /// The view-set file.
        file: PathBuf,
        /// The field, as a path (`views[2].base_from_flange`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A view's data file could not be read.
    #[error("view {view} ({name}): {source}")]
    ViewFile {
        /// The view's index.
        view: usize,
        /// The view's name.
        name: String,
        /// The reader's error (it names the file and the place).
        source: cellscan_io::Error,
    },
    /// A view's depth image could not be back-projected.
    #[error("view {view} ({name}): {source}")]
    Depth {
        /// The view's index.
        view: usize,
        /// The view's name.
        name: String,
        /// What does not fit.
        source: cellscan_io::DepthError,
    },
    /// A filter failed on a view or on the fused cloud.
    #[error("{what}: {source}")]
    Filter {
        /// `view 3 (name)` or `fusion`.
        what: String,
        /// The filter's error.
        source: cellscan_filter::Error,
    },
    /// Too few points are left in a view or in the model.
    #[error("{what}: {points} points left, at least {needed} needed")]
    TooFewPoints {
        /// `view 3 (name)` or `fusion`.
        what: String,
        /// Points left.
        points: usize,
        /// Points needed.
        needed: usize,
    },
    /// The pose graph could not be built or solved.
    #[error("pose graph: {0}")]
    Graph(#[from] GraphError),
    /// Views overlap nothing while the parameters require a connected set.
    #[error("views overlap no other view: {}", names.join(", "))]
    NotConnected {
        /// The isolated views' names.
        names: Vec<String>,
    },
    /// A parameter is out of range.
    #[error("parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
}

impl Error {
    /// Whether the user's input is at fault (a file, a field, a view's data, a parameter, an
    /// unconnected set with `require_connected`), rather than a failure inside the pipeline.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Read { .. }
            | Self::Syntax { .. }
            | Self::Field { .. }
            | Self::ViewFile { .. }
            | Self::Depth { .. }
            | Self::NotConnected { .. }
            | Self::InvalidParameter { .. } => true,
            Self::TooFewPoints { what, .. } => what.starts_with("view"),
            Self::Filter { .. } | Self::Graph(_) => false,
        }
    }
}
