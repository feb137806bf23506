//! Every point's `k` nearest points, searched once and read by several estimates.
//!
//! Normals, the border test and the along-normal projection of one cloud all ask for the same
//! neighbourhoods; searching them once instead of three times is a third of the cost. A prefix of
//! a list is the `k'`-nearest result for a smaller `k'` (lists are sorted by distance, then index,
//! the same order every query of [`SpatialIndex`] uses), so one search serves every `k' <= k`.

use crate::{Neighbor, SpatialIndex};
use cellscan_geom::Point3f;
use rayon::prelude::*;

/// The `k` nearest points of each point of a cloud (the point itself among them), nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct KnnLists {
    k: usize,
    /// Point `i`'s list is `flat[i * k..(i + 1) * k]`.
    flat: Vec<Neighbor>,
}

/// The most entries (points × `k`) lists are built for, 128 MB of them: callers with more search
/// each point's neighbours anew, as many times as they need them, and keep memory bounded.
pub const MAX_LIST_ENTRIES: usize = 1 << 24;

impl KnnLists {
    /// Whether lists of `k` neighbours for `points` points stay within [`MAX_LIST_ENTRIES`].
    pub fn fit(points: usize, k: usize) -> bool {
        points.saturating_mul(k.min(points).max(1)) <= MAX_LIST_ENTRIES
    }

    /// Searches the `k` nearest of every point of `points` in `index`, which must be built from
    /// `points` (then every query finds `min(k, points.len())` neighbours). `k` is clamped to
    /// `1..=points.len()`.
    pub fn build(points: &[Point3f], index: &impl SpatialIndex, k: usize) -> Self {
        let k = k.min(points.len()).max(1);
        let mut flat = vec![
            Neighbor {
                index: u32::MAX,
                dist_sq: f32::INFINITY,
            };
            points.len() * k
        ];
        flat.par_chunks_mut(k)
            .zip(points.par_iter())
            .for_each_init(Vec::new, |buf, (row, p)| {
                index.knn_within(p, k, f32::INFINITY, buf);
                for (slot, n) in row.iter_mut().zip(buf.iter()) {
                    *slot = *n;
                }
            });
        Self { k, flat }
    }

    /// The neighbours kept per point.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.flat.len() / self.k
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.flat.is_empty()
    }

    /// The `k.min(self.k())` nearest points of point `i`, nearest first (a point the index could
    /// not reach, which only a non-finite position is, has none).
    pub fn of(&self, i: usize, k: usize) -> &[Neighbor] {
        let row = &self.flat[i * self.k..(i + 1) * self.k];
        let found = row.iter().take_while(|n| n.index != u32::MAX).count();
        &row[..found.min(k)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::KdTree;

    #[test]
    fn lists_and_their_prefixes_are_the_queries_answers() {
        let points: Vec<Point3f> = (0..500u32)
            .map(|i| {
                let f = i as f32;
                Point3f::new((f * 0.37).sin(), (f * 0.11).cos(), (f * 0.07).sin() * 0.2)
            })
            .collect();
        let tree = KdTree::build(&points).unwrap();
        let lists = KnnLists::build(&points, &tree, 12);
        assert_eq!((lists.k(), lists.len()), (12, 500));
        let mut out = Vec::new();
        for (i, p) in points.iter().enumerate() {
            for k in [1, 5, 12, 30] {
                tree.knn_within(p, k.min(12), f32::INFINITY, &mut out);
                assert_eq!(lists.of(i, k), &out[..], "point {i}, k {k}");
            }
        }
    }

    #[test]
    fn lists_fit_up_to_the_budget() {
        assert!(KnnLists::fit(400_000, 40));
        assert!(KnnLists::fit(MAX_LIST_ENTRIES / 20, 20));
        assert!(!KnnLists::fit(MAX_LIST_ENTRIES / 20 + 1, 20));
        assert!(!KnnLists::fit(usize::MAX, 20));
    }

    #[test]
    fn k_is_clamped_to_the_cloud() {
        let points = vec![Point3f::new(0.0, 0.0, 0.0), Point3f::new(1.0, 0.0, 0.0)];
        let tree = KdTree::build(&points).unwrap();
        let lists = KnnLists::build(&points, &tree, 10);
        assert_eq!(lists.k(), 2);
        assert_eq!(lists.of(1, 10)[0].index, 1);
        assert_eq!(lists.of(1, 10)[1].index, 0);
    }
}
