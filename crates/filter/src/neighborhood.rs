//! Which neighbours a per-point estimate (normals, covariances, mean filter) looks at.

use crate::{Error, check};
use cellscan_cloud::{KnnLists, Neighbor, PointCloud, SpatialIndex};
use cellscan_geom::Point3f;

/// The neighbourhood of a point: the point itself is always part of it (it is in the index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighborhood {
    /// The `k` nearest points (PCL `setKSearch`, Open3D `KDTreeSearchParamKNN`).
    Knn {
        /// Number of points, the query point included.
        k: usize,
    },
    /// Every point within `radius_m` (PCL `setRadiusSearch`, Open3D `KDTreeSearchParamRadius`).
    Radius {
        /// Search radius in metres (inclusive).
        radius_m: f32,
    },
    /// At most `max_nn` nearest points within `radius_m` (Open3D `KDTreeSearchParamHybrid`).
    Hybrid {
        /// Search radius in metres (inclusive).
        radius_m: f32,
        /// Maximum number of points, the query point included.
        max_nn: usize,
    },
}

impl Neighborhood {
    /// Checks the parameters: `k >= 1`, a finite positive radius.
    pub(crate) fn validate(&self, step: &'static str) -> Result<(), Error> {
        match *self {
            Self::Knn { k } => check::at_least(step, "k", k, 1, "must be >= 1"),
            Self::Radius { radius_m } => check::positive(step, "radius_m", f64::from(radius_m)),
            Self::Hybrid { radius_m, max_nn } => {
                check::positive(step, "radius_m", f64::from(radius_m))?;
                check::at_least(step, "max_nn", max_nn, 1, "must be >= 1")
            }
        }
    }

    /// Writes the neighbourhood of `query` into `out`, nearest first.
    pub(crate) fn search(
        &self,
        index: &impl SpatialIndex,
        query: &Point3f,
        out: &mut Vec<Neighbor>,
    ) {
        match *self {
            Self::Knn { k } => index.knn_within(query, k, f32::INFINITY, out),
            Self::Radius { radius_m } => index.within(query, radius_m, out),
            Self::Hybrid { radius_m, max_nn } => index.knn_within(query, max_nn, radius_m, out),
        }
    }
}

/// Where a per-point estimate takes each point's neighbourhood from: searched in an index, or
/// read from lists searched before ([`KnnLists`], shared by several estimates of one cloud).
pub(crate) trait Neighbours: Sync {
    /// The neighbourhood of point `i` at `p`, nearest first (`buf` may hold it).
    fn of<'a>(&'a self, i: usize, p: &Point3f, buf: &'a mut Vec<Neighbor>) -> &'a [Neighbor];
}

/// A [`Neighborhood`] searched in an index.
pub(crate) struct Searched<'a, I> {
    pub(crate) index: &'a I,
    pub(crate) neighborhood: Neighborhood,
}

impl<I: SpatialIndex> Neighbours for Searched<'_, I> {
    fn of<'a>(&'a self, _: usize, p: &Point3f, buf: &'a mut Vec<Neighbor>) -> &'a [Neighbor] {
        self.neighborhood.search(self.index, p, buf);
        buf
    }
}

/// The first `k` of each point's [`KnnLists`] entry.
pub(crate) struct Listed<'a> {
    pub(crate) lists: &'a KnnLists,
    pub(crate) k: usize,
}

impl Neighbours for Listed<'_> {
    fn of<'a>(&'a self, i: usize, _: &Point3f, _: &'a mut Vec<Neighbor>) -> &'a [Neighbor] {
        self.lists.of(i, self.k)
    }
}

impl<'a> Listed<'a> {
    /// Checks that `lists` are of `cloud` and hold `k >= 1` neighbours per point.
    pub(crate) fn new(
        cloud: &PointCloud,
        lists: &'a KnnLists,
        k: usize,
        step: &'static str,
    ) -> Result<Self, Error> {
        check::cloud(cloud, step)?;
        check::at_least(step, "k", k, 1, "must be >= 1")?;
        if lists.len() != cloud.len() {
            return Err(Error::IndexMismatch {
                step,
                index_len: lists.len(),
                cloud_len: cloud.len(),
            });
        }
        if k > lists.k() {
            return Err(Error::NotEnoughPoints {
                step,
                needed: k,
                got: lists.k(),
            });
        }
        Ok(Self { lists, k })
    }
}
