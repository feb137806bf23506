//! Result collectors shared by every index: the bound, the tie rule and the output order live here once.
//!
//! A search offers each candidate whose squared distance is `<= worst()`; the collector keeps the ones the
//! query asked for. Indices prune a cell only when its lower bound is `> worst()`, so a tied point (same
//! distance, smaller index) in another cell is never skipped.

use crate::Neighbor;
use cellscan_geom::Point3f;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Squared distance in `f32`, summed as `(dx² + dy²) + dz²`.
///
/// Every index and every cell lower bound sums in this same order: float addition is monotone, so a
/// per-axis lower bound summed the same way never exceeds the distance it bounds.
#[inline(always)]
pub(crate) fn dist_sq(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dz = a[2] - b[2];
    (dx * dx + dy * dy) + dz * dz
}

/// The squared bound `max_dist²` (computed in `f32`), or `None` when nothing can match
/// (a negative or NaN bound).
#[inline]
pub(crate) fn bound_sq(max_dist: f32) -> Option<f32> {
    (max_dist >= 0.0).then_some(max_dist * max_dist)
}

/// Whether every coordinate is finite. Non-finite queries find nothing; non-finite points are not indexed.
#[inline]
pub(crate) fn is_finite(p: &[f32; 3]) -> bool {
    p[0].is_finite() && p[1].is_finite() && p[2].is_finite()
}

/// Total order of results: distance, then index.
#[inline]
pub(crate) fn cmp_neighbors(a: &Neighbor, b: &Neighbor) -> Ordering {
    a.dist_sq.total_cmp(&b.dist_sq).then(a.index.cmp(&b.index))
}

/// Receives candidates during a search.
pub(crate) trait Collector {
    /// The largest squared distance still worth offering (inclusive).
    fn worst(&self) -> f32;
    /// Offers a candidate with `dist_sq <= worst()`.
    fn offer(&mut self, dist_sq: f32, index: u32);
}

/// An index that can feed a [`Collector`] every candidate within its bound: the one method each
/// index writes itself; [`nearest_within`], [`knn_within`] and [`within`] turn it into the
/// [`crate::SpatialIndex`] queries with the same bound and ordering rules for every index.
pub(crate) trait Search {
    /// Offers `c` the points near `query` that can beat `c.worst()`.
    fn run<C: Collector>(&self, query: &Point3f, c: &mut C);
}

/// [`crate::SpatialIndex::nearest_within`] for any [`Search`].
pub(crate) fn nearest_within(s: &impl Search, query: &Point3f, max_dist: f32) -> Option<Neighbor> {
    let mut c = Nearest::new(bound_sq(max_dist)?);
    s.run(query, &mut c);
    c.result()
}

/// [`crate::SpatialIndex::knn_within`] for any [`Search`].
pub(crate) fn knn_within(
    s: &impl Search,
    query: &Point3f,
    k: usize,
    max_dist: f32,
    out: &mut Vec<Neighbor>,
) {
    out.clear();
    let Some(max_sq) = bound_sq(max_dist) else {
        return;
    };
    if k == 0 {
        return;
    }
    let mut c = Knn::new(k, max_sq, out);
    s.run(query, &mut c);
    c.finish();
}

/// [`crate::SpatialIndex::within`] for any [`Search`].
pub(crate) fn within(s: &impl Search, query: &Point3f, radius: f32, out: &mut Vec<Neighbor>) {
    out.clear();
    let Some(max_sq) = bound_sq(radius) else {
        return;
    };
    let mut c = Within::new(max_sq, out);
    s.run(query, &mut c);
    c.finish();
}

/// Keeps the single nearest point (ties: smaller index).
pub(crate) struct Nearest {
    best: f32,
    index: u32,
    found: bool,
}

impl Nearest {
    pub(crate) fn new(max_sq: f32) -> Self {
        Self {
            best: max_sq,
            index: u32::MAX,
            found: false,
        }
    }

    pub(crate) fn result(&self) -> Option<Neighbor> {
        self.found.then_some(Neighbor {
            index: self.index,
            dist_sq: self.best,
        })
    }
}

impl Collector for Nearest {
    #[inline(always)]
    fn worst(&self) -> f32 {
        self.best
    }

    #[inline(always)]
    fn offer(&mut self, dist_sq: f32, index: u32) {
        if !self.found || dist_sq < self.best || (dist_sq == self.best && index < self.index) {
            self.best = dist_sq;
            self.index = index;
            self.found = true;
        }
    }
}

/// Up to this `k`, the k nearest are kept sorted in place; above it, in a max-heap sorted at the end.
const KNN_SORTED_MAX: usize = 32;

/// A candidate ordered by (distance, index), for the heap.
#[derive(Clone, Copy, PartialEq)]
struct Ranked(Neighbor);

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> Ordering {
        cmp_neighbors(&self.0, &other.0)
    }
}

/// Keeps the `k` nearest points; [`Knn::finish`] leaves them sorted in the caller's vector.
///
/// Small `k` (the usual case: normals, ICP) inserts into a short sorted vector; large `k` uses a
/// max-heap, so `k` close to the cloud size stays `O(n log k)`.
pub(crate) struct Knn<'a> {
    k: usize,
    /// The bound while fewer than `k` are kept, then the `k`-th distance: asked for every
    /// candidate of every leaf, so kept here rather than looked up.
    worst: f32,
    out: &'a mut Vec<Neighbor>,
    heap: Option<BinaryHeap<Ranked>>,
}

impl<'a> Knn<'a> {
    /// `k` must be at least 1 (callers return early for `k == 0`).
    pub(crate) fn new(k: usize, max_sq: f32, out: &'a mut Vec<Neighbor>) -> Self {
        out.clear();
        let heap = (k > KNN_SORTED_MAX).then(BinaryHeap::new);
        Self {
            k,
            worst: max_sq,
            out,
            heap,
        }
    }

    /// Writes the result, nearest first.
    pub(crate) fn finish(self) {
        if let Some(heap) = self.heap {
            self.out
                .extend(heap.into_sorted_vec().into_iter().map(|r| r.0));
        }
    }
}

impl Collector for Knn<'_> {
    #[inline(always)]
    fn worst(&self) -> f32 {
        self.worst
    }

    #[inline]
    fn offer(&mut self, dist_sq: f32, index: u32) {
        let cand = Neighbor { index, dist_sq };
        if let Some(heap) = &mut self.heap {
            if heap.len() < self.k {
                heap.push(Ranked(cand));
            } else if let Some(mut top) = heap.peek_mut()
                && cmp_neighbors(&cand, &top.0) == Ordering::Less
            {
                *top = Ranked(cand);
            }
            if heap.len() == self.k
                && let Some(top) = heap.peek()
            {
                self.worst = top.0.dist_sq;
            }
            return;
        }
        // Results are short here: one insertion-sort step from the back, shifting in place.
        let mut pos = if self.out.len() == self.k {
            if cmp_neighbors(&cand, &self.out[self.k - 1]) != Ordering::Less {
                return;
            }
            self.k - 1
        } else {
            self.out.push(cand);
            self.out.len() - 1
        };
        while pos > 0 && cmp_neighbors(&cand, &self.out[pos - 1]) == Ordering::Less {
            self.out[pos] = self.out[pos - 1];
            pos -= 1;
        }
        self.out[pos] = cand;
        if self.out.len() == self.k {
            self.worst = self.out[self.k - 1].dist_sq;
        }
    }
}

/// Keeps every point within the bound; [`Within::finish`] sorts them.
pub(crate) struct Within<'a> {
    max_sq: f32,
    out: &'a mut Vec<Neighbor>,
}

impl<'a> Within<'a> {
    pub(crate) fn new(max_sq: f32, out: &'a mut Vec<Neighbor>) -> Self {
        out.clear();
        Self { max_sq, out }
    }

    pub(crate) fn finish(self) {
        self.out.sort_unstable_by(cmp_neighbors);
    }
}

impl Collector for Within<'_> {
    #[inline(always)]
    fn worst(&self) -> f32 {
        self.max_sq
    }

    #[inline(always)]
    fn offer(&mut self, dist_sq: f32, index: u32) {
        self.out.push(Neighbor { index, dist_sq });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knn_keeps_k_smallest_with_index_ties() {
        let mut out = Vec::new();
        let mut c = Knn::new(2, 10.0, &mut out);
        for (d, i) in [(3.0, 5), (1.0, 9), (3.0, 2), (1.0, 4), (0.5, 7)] {
            if d <= c.worst() {
                c.offer(d, i);
            }
        }
        c.finish();
        let got: Vec<_> = out.iter().map(|n| n.index).collect();
        assert_eq!(got, vec![7, 4]);
    }

    #[test]
    fn knn_heap_mode_matches_sorted_mode() {
        let cands: Vec<(f32, u32)> = (0..500u32).map(|i| (((i * 37) % 101) as f32, i)).collect();
        let run = |k: usize| {
            let mut out = Vec::new();
            let mut c = Knn::new(k, 60.0, &mut out);
            for &(d, i) in &cands {
                if d <= c.worst() {
                    c.offer(d, i);
                }
            }
            c.finish();
            out
        };
        let big = run(200);
        assert_eq!(big.len(), 200);
        assert!(
            big.windows(2)
                .all(|w| cmp_neighbors(&w[0], &w[1]) == Ordering::Less)
        );
        assert_eq!(&big[..KNN_SORTED_MAX], &run(KNN_SORTED_MAX)[..]);
        let mut all: Vec<Neighbor> = cands
            .iter()
            .filter(|c| c.0 <= 60.0)
            .map(|&(dist_sq, index)| Neighbor { index, dist_sq })
            .collect();
        all.sort_unstable_by(cmp_neighbors);
        all.truncate(200);
        assert_eq!(big, all);
    }

    #[test]
    fn nearest_is_inclusive_and_prefers_small_index() {
        let mut c = Nearest::new(4.0);
        c.offer(4.0, 3);
        c.offer(4.0, 1);
        c.offer(4.0, 2);
        assert_eq!(
            c.result(),
            Some(Neighbor {
                index: 1,
                dist_sq: 4.0
            })
        );
    }

    #[test]
    fn negative_and_nan_bounds_match_nothing() {
        assert_eq!(bound_sq(-1.0), None);
        assert_eq!(bound_sq(f32::NAN), None);
        assert_eq!(bound_sq(f32::INFINITY), Some(f32::INFINITY));
        assert_eq!(bound_sq(0.0), Some(0.0));
    }
}
