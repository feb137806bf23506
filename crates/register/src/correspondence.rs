//! Data association: for each source point, its nearest target point within a radius, searched on an
//! index built once by the caller, then filtered (mutual check, normal compatibility, distance trimming).

use crate::Clouds;
use crate::clearance::{self, Clearance};
use crate::clouds::Estimate;
use cellscan_cloud::{BruteForce, KdTree, SpatialIndex};
use cellscan_geom::{Point3, Point3f};
use rayon::prelude::*;

/// One correspondence: a source point index, its target match and their squared distance (m²)
/// at the pose it was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Index into the source cloud.
    pub source: u32,
    /// Index into the target cloud.
    pub target: u32,
    /// Squared distance between the transformed source point and the target point, m².
    pub dist_sq: f64,
}

/// Finds the nearest indexed point of one query already expressed in the index's frame.
pub trait CorrespondenceSearch: Sync {
    /// The nearest point within `max_dist` metres (inclusive): `(index, squared distance in m²)`.
    fn nearest_within(&self, query: &Point3f, max_dist: f32) -> Option<(u32, f32)>;
}

impl CorrespondenceSearch for KdTree {
    #[inline]
    fn nearest_within(&self, query: &Point3f, max_dist: f32) -> Option<(u32, f32)> {
        SpatialIndex::nearest_within(self, query, max_dist).map(|n| (n.index, n.dist_sq))
    }
}

impl CorrespondenceSearch for BruteForce<'_> {
    fn nearest_within(&self, query: &Point3f, max_dist: f32) -> Option<(u32, f32)> {
        SpatialIndex::nearest_within(self, query, max_dist).map(|n| (n.index, n.dist_sq))
    }
}

impl<S: CorrespondenceSearch + ?Sized> CorrespondenceSearch for &S {
    #[inline]
    fn nearest_within(&self, query: &Point3f, max_dist: f32) -> Option<(u32, f32)> {
        (**self).nearest_within(query, max_dist)
    }
}

/// How correspondences are found and filtered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrespondenceParams {
    /// Largest distance between a transformed source point and its match, metres. Default 0.05.
    pub max_dist_m: f64,
    /// Keep a pair only when the source point is also the nearest source point of its target match
    /// (needs a source index). Default `false`.
    pub mutual: bool,
    /// Keep the pairs whose distance is at most this quantile of all pair distances (`1.0` keeps all).
    /// Default 1.0.
    pub trim_quantile: f64,
    /// Reject pairs whose normals (source normal rotated into the target frame) differ by more than
    /// this angle, radians; needs normals on both clouds. Default `None` (no check).
    pub max_normal_angle_rad: Option<f64>,
}

impl Default for CorrespondenceParams {
    fn default() -> Self {
        Self {
            max_dist_m: 0.05,
            mutual: false,
            trim_quantile: 1.0,
            max_normal_angle_rad: None,
        }
    }
}

/// Source clouds smaller than this are associated without the thread pool.
const SEQUENTIAL_BELOW: usize = 4096;

/// Finds and filters the correspondences of every source point at `estimate`, in source order.
///
/// `source_search` (an index over the source cloud, in the source frame) is used for the mutual check
/// when `params.mutual` is set. Deterministic: the output does not depend on the thread count.
pub fn associate<S: CorrespondenceSearch, Q: CorrespondenceSearch>(
    clouds: &Clouds<'_>,
    target_search: &S,
    source_search: Option<&Q>,
    params: &CorrespondenceParams,
    estimate: &Estimate,
) -> Vec<Pair> {
    associate_with(clouds, target_search, source_search, params, estimate, None)
}

/// [`associate`], skipping the source points that `clearance` (kept across the calls of one ICP
/// run, one entry per source point) shows cannot have a match, and searching the others within the
/// distance of their last nearest target point ([`clearance::bound_from_last`]): the same pairs.
pub(crate) fn associate_with<S: CorrespondenceSearch, Q: CorrespondenceSearch>(
    clouds: &Clouds<'_>,
    target_search: &S,
    source_search: Option<&Q>,
    params: &CorrespondenceParams,
    estimate: &Estimate,
    clearance: Option<&mut Clearance>,
) -> Vec<Pair> {
    let max_dist = params.max_dist_m as f32;
    let source_from_target = estimate.target_from_source.inverse();
    let min_cos = params.max_normal_angle_rad.map(f64::cos);
    let check_normals =
        min_cos.is_some() && !clouds.source_normals.is_empty() && !clouds.target_normals.is_empty();
    let mutual = if params.mutual { source_search } else { None };
    let pair_of = |(i, p): (usize, &Point3f), entry: Option<(&mut (Point3f, f32), &mut u32)>| {
        let q = (estimate.target_from_source * p.cast::<f64>()).cast::<f32>();
        let (j, d2) = match entry {
            Some((e, last)) => {
                if clearance::skip(e, &q, max_dist) {
                    *last = clearance::NO_MATCH;
                    return None;
                }
                let y = clouds.target.positions.get(*last as usize);
                let bound = clearance::bound_from_last(&q, y, max_dist);
                let found = match target_search.nearest_within(&q, bound) {
                    None if bound < max_dist => target_search.nearest_within(&q, max_dist),
                    found => found,
                };
                *last = found.map_or(clearance::NO_MATCH, |(j, _)| j);
                let wider = |far| target_search.nearest_within(&q, far).map(|(_, d2)| d2);
                clearance::record(e, q, found.is_some(), wider, max_dist);
                found?
            }
            None => target_search.nearest_within(&q, max_dist)?,
        };
        if let Some(index) = mutual {
            let y: Point3 = clouds.target.positions[j as usize].cast::<f64>();
            let back = (source_from_target * y).cast::<f32>();
            let (k, _) = index.nearest_within(&back, max_dist)?;
            if k as usize != i {
                return None;
            }
        }
        if check_normals && let Some(min_cos) = min_cos {
            let ns = estimate.rotation * clouds.source_normals[i].cast::<f64>();
            let nt = clouds.target_normals[j as usize].cast::<f64>();
            if ns.dot(&nt) < min_cos {
                return None;
            }
        }
        Some(Pair {
            source: i as u32,
            target: j,
            dist_sq: f64::from(d2),
        })
    };
    let positions = &clouds.source.positions;
    // Small clouds are searched on the calling thread: handing a few hundred queries to the pool
    // costs more than the queries (the same pairs in the same order either way).
    let sequential = positions.len() < SEQUENTIAL_BELOW;
    let mut pairs: Vec<Pair> = match clearance {
        Some(c) if c.len() == positions.len() => {
            let (entries, last) = c.entries_mut();
            if sequential {
                positions
                    .iter()
                    .enumerate()
                    .zip(entries.iter_mut().zip(last.iter_mut()))
                    .filter_map(|(ip, e)| pair_of(ip, Some(e)))
                    .collect()
            } else {
                positions
                    .par_iter()
                    .enumerate()
                    .zip(entries.par_iter_mut().zip(last.par_iter_mut()))
                    .filter_map(|(ip, e)| pair_of(ip, Some(e)))
                    .collect()
            }
        }
        _ if sequential => positions
            .iter()
            .enumerate()
            .filter_map(|ip| pair_of(ip, None))
            .collect(),
        _ => positions
            .par_iter()
            .enumerate()
            .filter_map(|ip| pair_of(ip, None))
            .collect(),
    };
    if params.trim_quantile < 1.0 && !pairs.is_empty() {
        let threshold = quantile(
            pairs.iter().map(|p| p.dist_sq).collect(),
            params.trim_quantile,
        );
        pairs.retain(|p| p.dist_sq <= threshold);
    }
    pairs
}

/// The `q`-quantile (`0 ≤ q ≤ 1`, nearest rank) of `values`; `values` must not be empty.
pub(crate) fn quantile(mut values: Vec<f64>, q: f64) -> f64 {
    let k = ((values.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, v, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    *v
}

#[cfg(test)]
mod tests {
    use super::*;
    use cellscan_cloud::PointCloud;
    use cellscan_geom::{Iso3, Vec3, Vec3f};

    fn grid(n: usize, spacing: f32) -> PointCloud {
        let mut positions = Vec::new();
        for i in 0..n {
            for j in 0..n {
                positions.push(Point3f::new(i as f32 * spacing, j as f32 * spacing, 0.0));
            }
        }
        let normals = vec![Vec3f::z(); positions.len()];
        PointCloud {
            positions,
            normals: Some(normals),
            ..PointCloud::default()
        }
    }

    #[test]
    fn radius_mutual_normals_and_trimming() {
        let target = grid(10, 0.01);
        let mut source = grid(10, 0.01);
        // Flip one source normal: rejected by the normal check.
        source.normals.as_mut().unwrap()[5] = -Vec3f::z();
        let tree = KdTree::build(&target.positions).unwrap();
        let source_tree = KdTree::build(&source.positions).unwrap();
        let clouds = Clouds::new(&target, &source);
        let shift = Estimate::new(Iso3::translation(0.003, 0.0, 0.0));
        let mut params = CorrespondenceParams {
            max_dist_m: 0.004,
            ..CorrespondenceParams::default()
        };
        let pairs = associate(&clouds, &tree, Some(&source_tree), &params, &shift);
        // The last column moves off the grid by 3 mm: still within 4 mm of the last target column.
        assert_eq!(pairs.len(), 100);
        assert!(pairs.windows(2).all(|w| w[0].source < w[1].source));
        params.max_dist_m = 0.002;
        let pairs = associate(&clouds, &tree, Some(&source_tree), &params, &shift);
        // Shifted by 3 mm with a 10 mm grid: only the last column (x = 93 mm) is > 2 mm from all targets.
        assert_eq!(pairs.len(), 0);
        params.max_dist_m = 0.008;
        params.mutual = true;
        let pairs = associate(&clouds, &tree, Some(&source_tree), &params, &shift);
        // Source column 9 maps to target column 9 whose nearest source (mapped back) is column 9 itself.
        assert!(pairs.iter().all(|p| p.source == p.target));
        params.mutual = false;
        params.max_normal_angle_rad = Some(0.5);
        let pairs = associate(&clouds, &tree, None::<&KdTree>, &params, &shift);
        assert!(pairs.iter().all(|p| p.source != 5));
        assert_eq!(pairs.len(), 99);
        params.max_normal_angle_rad = None;
        params.trim_quantile = 0.5;
        let rot = Estimate::new(Iso3::rotation(Vec3::z() * 0.05));
        let all = associate(
            &clouds,
            &tree,
            None::<&KdTree>,
            &CorrespondenceParams {
                trim_quantile: 1.0,
                ..params
            },
            &rot,
        );
        let trimmed = associate(&clouds, &tree, None::<&KdTree>, &params, &rot);
        assert!(trimmed.len() < all.len() && trimmed.len() >= all.len() / 2);
    }

    #[test]
    fn quantile_nearest_rank() {
        assert_eq!(quantile(vec![5.0, 1.0, 3.0, 2.0, 4.0], 0.5), 3.0);
        assert_eq!(quantile(vec![5.0, 1.0, 3.0], 1.0), 5.0);
        assert_eq!(quantile(vec![5.0, 1.0, 3.0], 0.0), 1.0);
    }

    #[test]
    fn skipping_far_points_finds_the_same_pairs() {
        // The source half off the target: its far half is skipped after the first search.
        let target = grid(40, 0.01);
        let mut source = grid(40, 0.01);
        for p in &mut source.positions {
            p.x += 0.25;
        }
        let tree = KdTree::build(&target.positions).unwrap();
        let clouds = Clouds::new(&target, &source);
        let params = CorrespondenceParams {
            max_dist_m: 0.012,
            ..CorrespondenceParams::default()
        };
        let mut clearance = Clearance::new(source.len());
        // Small steps, then a jump that brings the far points into range.
        let xs = [0.0, -0.002, -0.004, -0.005, -0.2, -0.21];
        for (k, x) in xs.into_iter().enumerate() {
            let est = Estimate::new(Iso3::new(
                Vec3::new(x, 0.001 * k as f64, 0.0),
                Vec3::z() * 0.002 * k as f64,
            ));
            let plain = associate(&clouds, &tree, None::<&KdTree>, &params, &est);
            let kept = associate_with(
                &clouds,
                &tree,
                None::<&KdTree>,
                &params,
                &est,
                Some(&mut clearance),
            );
            assert_eq!(plain, kept, "step {k}");
            assert!(!plain.is_empty());
        }
    }
}
