//! Mean filter: each point moved to the mean of its neighbourhood, or only along its normal.
//!
//! What each does to a corner and an edge (tested below on a cube corner):
//! - [`MeanFilterMode::Full`] moves a point to its neighbourhood's centroid. On a flat face it removes
//!   noise but also slides points along the surface where the neighbourhood is one-sided: the border of a
//!   surface shrinks inwards. At a convex corner of a cube the centroid lies inside the solid on the
//!   diagonal, so the corner is rounded off (by about a third of the neighbourhood radius per axis);
//!   edges are rounded the same way across the edge.
//! - [`MeanFilterMode::AlongNormal`] moves a point by `n nᵀ (c - p)` only: on faces it removes the noise
//!   across the surface and nothing else (no tangential drift, borders keep their place, edges whose
//!   points carry face normals stay where they are along the face). At the corner itself the PCA normal
//!   is the diagonal, so the corner point is pulled in exactly as much as by the full mean.

use crate::neighborhood::{Listed, Neighbours, Searched};
use crate::{Error, Neighborhood, check};
use cellscan_cloud::{KnnLists, PointCloud, SpatialIndex};
use cellscan_geom::Point3f;
use nalgebra::Vector3;
use rayon::prelude::*;

const STEP: &str = "mean_filter";

/// Which part of the move towards the neighbourhood mean is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeanFilterMode {
    /// `p ← c`, the mean of the neighbourhood (the point included).
    Full,
    /// `p ← p + n nᵀ (c - p)`: only along the point's unit normal (needs `cloud.normals`).
    AlongNormal,
}

/// Parameters of [`mean_filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanFilterParams {
    /// Neighbourhood of each point (the point included). Default `Knn { k: 10 }`.
    pub neighborhood: Neighborhood,
    /// Full or along-normal move. Default [`MeanFilterMode::Full`].
    pub mode: MeanFilterMode,
}

impl Default for MeanFilterParams {
    fn default() -> Self {
        Self {
            neighborhood: Neighborhood::Knn { k: 10 },
            mode: MeanFilterMode::Full,
        }
    }
}

/// Moves every point towards the mean of its neighbourhood in the input (all moves are computed from
/// the unfiltered positions, so the result does not depend on the order or the thread count).
/// Normals, covariances and curvatures are left as they were: estimate them again when they matter.
/// `index` must be built from `cloud.positions`.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::IndexMismatch`], [`Error::InvalidParameter`],
/// [`Error::NotEnoughPoints`] when a `Knn` asks for more points than the cloud has,
/// [`Error::MissingAttribute`] for `AlongNormal` without normals.
pub fn mean_filter(
    cloud: &mut PointCloud,
    index: &impl SpatialIndex,
    params: &MeanFilterParams,
) -> Result<(), Error> {
    check::cloud_and_index(cloud, index, STEP)?;
    params.neighborhood.validate(STEP)?;
    if let Neighborhood::Knn { k } = params.neighborhood
        && k > cloud.len()
    {
        return Err(Error::NotEnoughPoints {
            step: STEP,
            needed: k,
            got: cloud.len(),
        });
    }
    let search = Searched {
        index,
        neighborhood: params.neighborhood,
    };
    mean_filter_with(cloud, &search, params.mode)
}

/// [`mean_filter`] over each point's first `k` neighbours in `lists` (built from `cloud`), which
/// other estimates of the same cloud may read too.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::IndexMismatch`] for lists of another
/// cloud, [`Error::InvalidParameter`] for `k == 0`, [`Error::NotEnoughPoints`] when the lists
/// hold fewer than `k`, [`Error::MissingAttribute`] for `AlongNormal` without normals.
pub fn mean_filter_from_lists(
    cloud: &mut PointCloud,
    lists: &KnnLists,
    k: usize,
    mode: MeanFilterMode,
) -> Result<(), Error> {
    let listed = Listed::new(cloud, lists, k, STEP)?;
    mean_filter_with(cloud, &listed, mode)
}

fn mean_filter_with(
    cloud: &mut PointCloud,
    neighbours: &impl Neighbours,
    mode: MeanFilterMode,
) -> Result<(), Error> {
    let normals = match (mode, cloud.normals.as_deref()) {
        (MeanFilterMode::AlongNormal, None) => {
            return Err(Error::MissingAttribute {
                step: STEP,
                attribute: "normals",
            });
        }
        (MeanFilterMode::AlongNormal, Some(n)) => Some(n),
        (MeanFilterMode::Full, _) => None,
    };
    let points = &cloud.positions;
    let moved: Vec<Point3f> = points
        .par_iter()
        .enumerate()
        .map_init(Vec::new, |buf, (i, p)| {
            let found = neighbours.of(i, p, buf);
            if found.is_empty() {
                return *p;
            }
            // Mean of the offsets from p, in f64 (small numbers, no cancellation).
            let q = p.coords.cast::<f64>();
            let mut sum = Vector3::<f64>::zeros();
            for nb in found {
                sum += points[nb.index as usize].coords.cast::<f64>() - q;
            }
            let offset = sum / found.len() as f64;
            let step = match normals {
                Some(normals) => {
                    let n = normals[i].cast::<f64>();
                    n * n.dot(&offset)
                }
                None => offset,
            };
            Point3f::from((q + step).cast::<f32>())
        })
        .collect();
    cloud.positions = moved;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{tree, with_threads};
    use cellscan_geom::Vec3f;

    #[test]
    fn lists_give_the_searched_moves() {
        let points: Vec<Point3f> = crate::testing::grid(25, 25, 0.01)
            .into_iter()
            .enumerate()
            .map(|(i, p)| Point3f::new(p.x, p.y, 0.003 * ((i * 104_729) % 11) as f32))
            .collect();
        let index = tree(points.clone());
        let lists = KnnLists::build(&points, &index, 10);
        for mode in [MeanFilterMode::Full, MeanFilterMode::AlongNormal] {
            let mut searched = PointCloud::from_positions(points.clone());
            searched.normals = Some(vec![Vec3f::z(); points.len()]);
            let mut listed = searched.clone();
            let params = MeanFilterParams {
                neighborhood: Neighborhood::Knn { k: 8 },
                mode,
            };
            mean_filter(&mut searched, &index, &params).unwrap();
            mean_filter_from_lists(&mut listed, &lists, 8, mode).unwrap();
            assert_eq!(searched.positions, listed.positions, "{mode:?}");
        }
    }

    fn noisy_point() -> PointCloud {
        PointCloud {
            positions: vec![
                Point3f::new(0.2, 0.0, 0.5),
                Point3f::new(-1.0, -1.0, 0.0),
                Point3f::new(1.0, -1.0, 0.0),
                Point3f::new(-1.0, 1.0, 0.0),
                Point3f::new(1.0, 1.0, 0.0),
            ],
            normals: Some(vec![Vec3f::z(); 5]),
            ..PointCloud::default()
        }
    }

    #[test]
    fn full_and_along_normal_by_hand() {
        // k = 5 takes all points: centroid (0.04, 0, 0.1). Full mean moves the first point there;
        // along z it keeps x = 0.2 and only drops to z = 0.1.
        let mut c = noisy_point();
        let index = tree(c.positions.clone());
        let params = MeanFilterParams {
            neighborhood: Neighborhood::Knn { k: 5 },
            mode: MeanFilterMode::Full,
        };
        mean_filter(&mut c, &index, &params).unwrap();
        assert!((c.positions[0] - Point3f::new(0.04, 0.0, 0.1)).norm() < 1e-6);
        let mut c = noisy_point();
        mean_filter(
            &mut c,
            &index,
            &MeanFilterParams {
                mode: MeanFilterMode::AlongNormal,
                ..params
            },
        )
        .unwrap();
        assert!((c.positions[0] - Point3f::new(0.2, 0.0, 0.1)).norm() < 1e-6);
        // The corner (1, 1, 0) along z: all neighbours at z <= 0.5: moves up by 0.1 only.
        assert!((c.positions[4] - Point3f::new(1.0, 1.0, 0.1)).norm() < 1e-6);
        c.normals = None;
        assert!(matches!(
            mean_filter(
                &mut c,
                &index,
                &MeanFilterParams {
                    mode: MeanFilterMode::AlongNormal,
                    ..params
                }
            ),
            Err(Error::MissingAttribute {
                attribute: "normals",
                ..
            })
        ));
    }

    #[test]
    fn cube_corner_is_pulled_in_along_the_diagonal() {
        // Three faces of a cube meeting at the origin, sampled every 0.1 m up to 0.5 m.
        let mut pts = vec![Point3f::origin()];
        for i in 0..=5 {
            for j in 0..=5 {
                let (a, b) = (i as f32 * 0.1, j as f32 * 0.1);
                if i + j > 0 {
                    pts.push(Point3f::new(a, b, 0.0)); // z = 0
                }
                if j > 0 {
                    pts.push(Point3f::new(0.0, a, b)); // x = 0, z > 0
                }
                if i > 0 && j > 0 {
                    pts.push(Point3f::new(a, 0.0, b)); // y = 0, x > 0, z > 0
                }
            }
        }
        let index = tree(pts.clone());
        let params = MeanFilterParams {
            neighborhood: Neighborhood::Radius { radius_m: 0.15 },
            mode: MeanFilterMode::Full,
        };
        let mut full = PointCloud::from_positions(pts.clone());
        mean_filter(&mut full, &index, &params).unwrap();
        // Neighbours of the origin within 0.15: itself, the three axis points at 0.1 and three face
        // diagonals at 0.141: on each axis (0.1 + 0.1 + 0.1) / 7 = 0.3 / 7.
        let c = full.positions[0];
        assert!(
            (c - Point3f::new(0.3 / 7.0, 0.3 / 7.0, 0.3 / 7.0)).norm() < 1e-6,
            "{c}"
        );
        let mut along = PointCloud::from_positions(pts);
        along.normals = Some(vec![Vec3f::new(1.0, 1.0, 1.0).normalize(); along.len()]);
        mean_filter(
            &mut along,
            &index,
            &MeanFilterParams {
                mode: MeanFilterMode::AlongNormal,
                ..params
            },
        )
        .unwrap();
        assert!((along.positions[0] - c).norm() < 1e-6);
    }

    #[test]
    fn same_output_for_one_and_two_threads() {
        let mut g = crate::rng::SplitMix64::new(4);
        let mut f = || (g.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        let pts: Vec<Point3f> = (0..2000)
            .map(|_| Point3f::new(f(), f(), 0.01 * f()))
            .collect();
        let index = tree(pts.clone());
        let run = |t| {
            with_threads(t, || {
                let mut c = PointCloud::from_positions(pts.clone());
                mean_filter(&mut c, &index, &MeanFilterParams::default()).unwrap();
                c
            })
        };
        assert_eq!(run(1), run(2));
    }
}
