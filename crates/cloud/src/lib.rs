//! Point clouds and triangle meshes, and the spatial indices every algorithm searches them with.
//!
//! Storage is `f32` (positions, normals, colors), math is `f64` (DESIGN.md, "Precision").
//! Attributes are optional and, when present, have one entry per point; [`PointCloud::validate`]
//! checks that invariant for data built by hand.

mod aabb;
mod brute_force;
mod collect;
mod error;
mod kd_tree;
mod knn_lists;
mod mesh;
mod point_cloud;
mod spatial_index;
mod voxel_hash;

pub use aabb::Aabb;
pub use brute_force::BruteForce;
pub use error::Error;
pub use kd_tree::KdTree;
pub use knn_lists::{KnnLists, MAX_LIST_ENTRIES};
pub use mesh::TriMesh;
pub use point_cloud::{Attributes, PointCloud};
pub use spatial_index::{Neighbor, SpatialIndex};
pub use voxel_hash::VoxelHash;
