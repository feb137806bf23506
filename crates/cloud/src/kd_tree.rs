//! A flat, implicit kd-tree over `f32` points: the general-purpose [`SpatialIndex`].
//!
//! Layout: the points are reordered once into leaf buckets of 16 to 32 points, stored as separate
//! x, y, z and original-index arrays so that a leaf's distances are computed four or eight at a time
//! (the loop vectorises; the scan of a leaf is most of a query's cost). The tree above them is complete, split at the median of the widest
//! axis (`select_nth_unstable_by`), so a node's point range is implied by its position and only the
//! split value and axis are stored (8 bytes a node, in pre-order: a subtree is contiguous, which lets
//! the build hand disjoint halves to rayon). Searches descend the near side first and visit the far side
//! only when the cell's lower bound (per-axis offsets, nanoflann style) is within the current worst
//! candidate and the query's bound.
//!
//! Why our own tree and not kiddo 6 (`ImmutableKdTree`, `nearest_one`): measured side by side by
//! `benches/spatial_index.rs` (1M points on a wavy height field, 1M single-threaded nearest queries,
//! 2 shared cores, 2026-12-13), time ours / kiddo, median of 5 interleaved rounds, two runs:
//! build 0.90 / 0.94, scan-order queries 0.88 / 0.82, random-order queries 0.55 / 0.56; with the
//! per-axis leaf arrays (2026-12-14, load 2.7, three runs) scan order 0.66 / 0.69 / 0.67 (0.77 before,
//! same run), random order 0.57 / 0.64 / 0.62 (0.67). It also gives
//! the trait's exact semantics (inclusive bound, ties by index, a bound that prunes) without
//! post-processing.

use crate::collect::{self, Collector, Search, dist_sq, is_finite};
use crate::{Error, Neighbor, SpatialIndex};
use cellscan_geom::Point3f;

/// Leaves hold at most this many points (and at least half of it, when the tree has more than one leaf).
const LEAF_MAX: usize = 32;
/// Ranges larger than this are built in parallel.
const PARALLEL_MIN: usize = 32 * 1024;

/// One stored point: its position and its index in the cloud the tree was built from.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Entry {
    p: [f32; 3],
    index: u32,
}

/// An inner node: the split value on `axis`. Left holds `<= split`, right holds `>= split`.
#[derive(Debug, Clone, Copy, Default)]
struct Node {
    split: f32,
    axis: u32,
}

/// A kd-tree over a fixed set of points, built once, queried from many threads.
///
/// Points with a non-finite coordinate are not indexed (a search never returns them) but keep their
/// place in the numbering: [`Neighbor::index`] is always the position in the slice given to
/// [`KdTree::build`]. Build and queries are deterministic, whatever the thread count.
#[derive(Debug, Clone)]
pub struct KdTree {
    nodes: Vec<Node>,
    /// The points' coordinates in leaf order, one array per axis.
    coords: [Vec<f32>; 3],
    /// The points' indices in the slice given to [`KdTree::build`], in leaf order.
    ids: Vec<u32>,
    /// Levels of inner nodes; `0` means a single leaf.
    height: u32,
    /// Number of points given at build (including the non-finite ones).
    len: usize,
}

impl KdTree {
    /// Builds the tree over `points` (in parallel above 32k points).
    ///
    /// # Errors
    /// [`Error::TooManyPoints`] when there are more than `u32::MAX` points (indices are `u32`).
    pub fn build(points: &[Point3f]) -> Result<Self, Error> {
        if points.len() > u32::MAX as usize {
            return Err(Error::TooManyPoints {
                points: points.len(),
                max: u32::MAX as usize,
            });
        }
        let mut entries: Vec<Entry> = points
            .iter()
            .enumerate()
            .map(|(i, p)| Entry {
                p: [p.x, p.y, p.z],
                index: i as u32,
            })
            .filter(|e| is_finite(&e.p))
            .collect();
        let mut height = 0u32;
        while entries.len() > (LEAF_MAX << height) {
            height += 1;
        }
        let mut nodes = vec![Node::default(); (1usize << height) - 1];
        build_subtree(&mut entries, &mut nodes, height);
        let coords = [0, 1, 2].map(|a| entries.iter().map(|e| e.p[a]).collect());
        Ok(Self {
            nodes,
            coords,
            ids: entries.iter().map(|e| e.index).collect(),
            height,
            len: points.len(),
        })
    }

    /// The search kernel: visits the subtree at `pos` (of `h` inner levels, points `lo..hi`).
    ///
    /// `offs[a]` is the squared distance from the query to the current cell along axis `a`; their sum
    /// (in [`dist_sq`]'s order) is a lower bound on the distance to every point of the cell.
    #[inline]
    fn search<C: Collector>(
        &self,
        q: &[f32; 3],
        pos: usize,
        h: u32,
        lo: usize,
        hi: usize,
        offs: &mut [f32; 3],
        c: &mut C,
    ) {
        if h == 0 {
            let [xs, ys, zs] = &self.coords;
            let mut d = [0.0f32; LEAF_MAX];
            let n = hi - lo;
            for (((d, x), y), z) in d[..n]
                .iter_mut()
                .zip(&xs[lo..hi])
                .zip(&ys[lo..hi])
                .zip(&zs[lo..hi])
            {
                *d = dist_sq(q, &[*x, *y, *z]);
            }
            for (d, &index) in d[..n].iter().zip(&self.ids[lo..hi]) {
                if *d <= c.worst() {
                    c.offer(*d, index);
                }
            }
            return;
        }
        let node = self.nodes[pos];
        let mid = lo + (hi - lo) / 2;
        let axis = node.axis as usize;
        let diff = q[axis] - node.split;
        let left = pos + 1;
        let right = pos + (1usize << (h - 1));
        let (near, near_lo, near_hi, far, far_lo, far_hi) = if diff < 0.0 {
            (left, lo, mid, right, mid, hi)
        } else {
            (right, mid, hi, left, lo, mid)
        };
        self.search(q, near, h - 1, near_lo, near_hi, offs, c);
        let old = offs[axis];
        offs[axis] = diff * diff;
        if (offs[0] + offs[1]) + offs[2] <= c.worst() {
            self.search(q, far, h - 1, far_lo, far_hi, offs, c);
        }
        offs[axis] = old;
    }
}

/// Builds the subtree over `entries` whose inner nodes (pre-order) are `nodes`.
fn build_subtree(entries: &mut [Entry], nodes: &mut [Node], h: u32) {
    if h == 0 {
        return;
    }
    let axis = widest_axis(entries);
    let mid = entries.len() / 2;
    entries.select_nth_unstable_by(mid, |a, b| a.p[axis].total_cmp(&b.p[axis]));
    nodes[0] = Node {
        split: entries[mid].p[axis],
        axis: axis as u32,
    };
    let parallel = entries.len() >= PARALLEL_MIN;
    let (left_entries, right_entries) = entries.split_at_mut(mid);
    let (left_nodes, right_nodes) = nodes[1..].split_at_mut((1usize << (h - 1)) - 1);
    if parallel {
        rayon::join(
            || build_subtree(left_entries, left_nodes, h - 1),
            || build_subtree(right_entries, right_nodes, h - 1),
        );
    } else {
        build_subtree(left_entries, left_nodes, h - 1);
        build_subtree(right_entries, right_nodes, h - 1);
    }
}

/// The axis along which the points spread the most (first one on ties).
fn widest_axis(entries: &[Entry]) -> usize {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for e in entries {
        for a in 0..3 {
            lo[a] = lo[a].min(e.p[a]);
            hi[a] = hi[a].max(e.p[a]);
        }
    }
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let mut axis = 0;
    for a in 1..3 {
        if ext[a] > ext[axis] {
            axis = a;
        }
    }
    axis
}

impl Search for KdTree {
    /// Runs a search from the root, unless the query or the bound rules every point out.
    fn run<C: Collector>(&self, query: &Point3f, c: &mut C) {
        let q = [query.x, query.y, query.z];
        if is_finite(&q) && !self.ids.is_empty() {
            let mut offs = [0.0f32; 3];
            self.search(&q, 0, self.height, 0, self.ids.len(), &mut offs, c);
        }
    }
}

impl SpatialIndex for KdTree {
    fn len(&self) -> usize {
        self.len
    }

    fn nearest_within(&self, query: &Point3f, max_dist: f32) -> Option<Neighbor> {
        collect::nearest_within(self, query, max_dist)
    }

    fn knn_within(&self, query: &Point3f, k: usize, max_dist: f32, out: &mut Vec<Neighbor>) {
        collect::knn_within(self, query, k, max_dist, out);
    }

    fn within(&self, query: &Point3f, radius: f32, out: &mut Vec<Neighbor>) {
        collect::within(self, query, radius, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<Point3f> {
        (0..n)
            .map(|i| Point3f::new((i % 10) as f32, ((i / 10) % 10) as f32, (i / 100) as f32))
            .collect()
    }

    #[test]
    fn leaves_respect_the_bucket_bounds() {
        for n in [0, 1, 31, 32, 33, 1000, 4097] {
            let t = KdTree::build(&grid(n)).unwrap();
            let leaves = 1usize << t.height;
            assert!(n <= leaves * LEAF_MAX, "n={n}");
            if t.height > 0 {
                assert!(n / leaves >= LEAF_MAX / 2, "n={n}");
            }
            assert_eq!(t.nodes.len(), leaves - 1);
        }
    }

    #[test]
    fn finds_exact_points_of_a_grid() {
        let pts = grid(1000);
        let t = KdTree::build(&pts).unwrap();
        for (i, p) in pts.iter().enumerate() {
            let n = t.nearest_within(p, 0.0).unwrap();
            assert_eq!(n.index as usize, i);
            assert_eq!(n.dist_sq, 0.0);
        }
        // Six neighbours at distance 1 around an interior point, plus itself.
        let mut out = Vec::new();
        t.within(&Point3f::new(5.0, 5.0, 5.0), 1.0, &mut out);
        assert_eq!(out.len(), 7);
        assert_eq!(out[0].index, 555);
        let rest: Vec<u32> = out[1..].iter().map(|n| n.index).collect();
        assert_eq!(rest, vec![455, 545, 554, 556, 565, 655]);
    }

    #[test]
    fn non_finite_points_are_skipped_but_keep_their_numbering() {
        let pts = vec![
            Point3f::new(f32::NAN, 0.0, 0.0),
            Point3f::new(1.0, 0.0, 0.0),
            Point3f::new(f32::INFINITY, 0.0, 0.0),
        ];
        let t = KdTree::build(&pts).unwrap();
        assert_eq!(t.len(), 3);
        let n = t.nearest_within(&Point3f::origin(), f32::INFINITY).unwrap();
        assert_eq!(n.index, 1);
    }
}
