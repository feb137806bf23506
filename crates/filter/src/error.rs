//! Errors of cellscan-filter.

/// What can go wrong in a filter. Each variant names the step (`"voxel_downsample"`, ...) it came from.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The input cloud has no points.
    #[error("{step}: the cloud is empty")]
    EmptyCloud {
        /// The filter that was asked to run.
        step: &'static str,
    },
    /// The cloud has fewer points than the filter needs (e.g. fewer than `k`).
    #[error("{step}: needs at least {needed} points, the cloud has {got}")]
    NotEnoughPoints {
        /// The filter that was asked to run.
        step: &'static str,
        /// Points needed.
        needed: usize,
        /// Points present.
        got: usize,
    },
    /// A parameter is out of its valid range.
    #[error("{step}: parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The filter that was asked to run.
        step: &'static str,
        /// Parameter name as in the `*Params` struct.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The voxel grid would need more cells than a 64-bit key (or an `i64` index per axis) can hold.
    #[error(
        "{step}: voxel size {voxel_size_m} m is too small for a cloud spanning {extent_m:?} m: \
         the grid index would overflow ({cells_per_axis:?} cells per axis)"
    )]
    GridOverflow {
        /// The filter that was asked to run.
        step: &'static str,
        /// The voxel edge length asked for, in metres.
        voxel_size_m: f64,
        /// The cloud's extent per axis, in metres.
        extent_m: [f64; 3],
        /// Cells per axis the grid would need (saturated at `f64` precision).
        cells_per_axis: [f64; 3],
    },
    /// A point has a NaN or infinite coordinate; keep only `finite_indices` first.
    #[error(
        "{step}: point {index} has a non-finite coordinate ({x}, {y}, {z}); remove such points first"
    )]
    NonFinite {
        /// The filter that was asked to run.
        step: &'static str,
        /// Index of the first offending point.
        index: usize,
        /// Its x coordinate.
        x: f32,
        /// Its y coordinate.
        y: f32,
        /// Its z coordinate.
        z: f32,
    },
    /// The filter needs an attribute the cloud does not carry.
    #[error("{step}: the cloud has no {attribute}")]
    MissingAttribute {
        /// The filter that was asked to run.
        step: &'static str,
        /// Attribute name (`normals`, ...).
        attribute: &'static str,
    },
    /// A chunk of a stream carries other attributes (normals, colors, intensities) than the first.
    #[error(
        "{step}: the chunk starting at point {first_point} carries other attributes than the first chunk"
    )]
    AttributeMismatch {
        /// The filter that was asked to run.
        step: &'static str,
        /// Index in the stream of the chunk's first point.
        first_point: u64,
    },
    /// The spatial index was not built from this cloud (different number of points).
    #[error("{step}: the spatial index holds {index_len} points, the cloud has {cloud_len}")]
    IndexMismatch {
        /// The filter that was asked to run.
        step: &'static str,
        /// Points in the index.
        index_len: usize,
        /// Points in the cloud.
        cloud_len: usize,
    },
    /// The data has no solution for this filter (e.g. a plane through collinear points).
    #[error("{step}: {what}")]
    Degenerate {
        /// The filter that was asked to run.
        step: &'static str,
        /// What is degenerate.
        what: &'static str,
    },
    /// An error from cellscan-cloud (e.g. an attribute of the wrong length).
    #[error("{step}: {source}")]
    Cloud {
        /// The filter that was asked to run.
        step: &'static str,
        /// The underlying error.
        source: cellscan_cloud::Error,
    },
}
