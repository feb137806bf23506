//! Point cloud preprocessing: voxel-average (in memory or streamed in chunks) and uniform/random downsampling, mean filters, the
//! ray-plane filter (a depth camera's noise removed along its rays), statistical
//! and radius outlier removal, crops, normals, GICP covariances, RANSAC planes and Euclidean clusters.
//!
//! Every filter takes a [`PointCloud`](cellscan_cloud::PointCloud), a `*Params` struct with documented
//! defaults and, where it searches neighbours, a [`SpatialIndex`](cellscan_cloud::SpatialIndex) built
//! from that cloud by the caller (build it once, reuse it for normals, outliers and clustering).
//! Filters that remove points return the kept indices, so every attribute follows through
//! [`PointCloud::select`](cellscan_cloud::PointCloud::select).
//!
//! All of it runs in parallel with rayon and is deterministic: the output is the same, bit for bit,
//! whatever the thread count (seeded randomness, fixed-order reductions).

mod check;
mod cluster;
mod covariances;
mod crop;
mod downsample;
mod eigen3;
mod error;
mod mean_filter;
mod neighborhood;
mod normals;
mod orient_normals;
mod pca;
mod radius_outlier;
mod ransac_plane;
mod ray_plane_filter;
mod rng;
mod statistical_outlier;
#[cfg(test)]
mod testing;
mod voxel_downsample;
mod voxel_mean;
mod voxel_stream;

pub use cluster::{ClusterParams, euclidean_clusters, largest_cluster};
pub use covariances::{
    CovarianceRegularization, CovariancesParams, CovariancesReport, estimate_covariances,
};
pub use crop::{
    OrientedBox, RangeCropParams, crop_box, crop_oriented_box, crop_range, finite_indices,
};
pub use downsample::{
    RandomDownsampleParams, UniformDownsampleParams, random_downsample, uniform_downsample,
};
pub use error::Error;
pub use mean_filter::{MeanFilterMode, MeanFilterParams, mean_filter, mean_filter_from_lists};
pub use neighborhood::Neighborhood;
pub use normals::{
    NormalOrientation, NormalsParams, NormalsReport, estimate_normals, estimate_normals_from_lists,
};
pub use orient_normals::{
    ConsistentOrientationParams, OrientationReport, SeedOrientation, orient_normals_consistent,
};
pub use radius_outlier::{RadiusOutlierParams, radius_outlier_removal};
pub use ransac_plane::{
    Plane, PlaneSegmentation, PlaneSegmentationParams, complement, segment_plane,
};
pub use ray_plane_filter::{RayPlaneParams, RayPlaneReport, ray_plane_filter};
pub use statistical_outlier::{StatisticalOutlierParams, statistical_outlier_removal};
pub use voxel_downsample::{VoxelAnchor, VoxelDownsampleParams, voxel_downsample};
pub use voxel_stream::VoxelStream;
