//! How far each unmatched source point is from the target, kept across ICP iterations so that a point
//! that cannot have come within the correspondence bound is not searched again.
//!
//! A source point with no target point within the bound `r` at its query position `q₀` is searched
//! once more with a wider bound `FAR · r`, which gives its clearance `c` (its nearest target point's
//! distance, or `FAR · r` when there is none). By the triangle inequality, at a later query position `q`
//! every target point is at least `c − |q − q₀|` away, so while `|q − q₀| < c − r` the point still has
//! no match and its search is skipped: the same pairs as searching every point, fewer searches. On
//! partly overlapping views (a third or more of a view outside the other) most of those points
//! are far outside the bound and stay skipped for the whole stage.

use cellscan_geom::Point3f;

/// The wider bound of the second search, in correspondence bounds.
const FAR: f32 = 4.0;

/// No nearest target point known (the entry of [`Clearance::entries_mut`]'s second slice).
pub(crate) const NO_MATCH: u32 = u32::MAX;

/// Each source point's last query position and clearance (0: matched, or not yet searched), and its
/// last nearest target point.
#[derive(Debug, Clone, Default)]
pub(crate) struct Clearance {
    points: Vec<(Point3f, f32)>,
    last: Vec<u32>,
}

impl Clearance {
    /// Room for `n` source points, none known yet.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            points: vec![(Point3f::origin(), 0.0); n],
            last: vec![NO_MATCH; n],
        }
    }

    /// The number of source points it covers.
    pub(crate) fn len(&self) -> usize {
        self.points.len()
    }

    /// The per-point entries, to be read and updated by [`skip`] and [`record`], and each point's
    /// last nearest target point (for [`bound_from_last`]).
    pub(crate) fn entries_mut(&mut self) -> (&mut [(Point3f, f32)], &mut [u32]) {
        (&mut self.points, &mut self.last)
    }
}

/// The search bound of a point queried at `q` whose last nearest target point `y` is now `d` away:
/// its nearest target point is at most `d` away, so a search within `min(d, max_dist)` (rounded up by
/// two `f32` steps, so that `y` itself passes the index's `f32` test) finds what a search within
/// `max_dist` finds, the same point and distance, and the index can prune with the tighter bound
/// from the start. `max_dist` when there is no `y`.
#[inline]
pub(crate) fn bound_from_last(q: &Point3f, y: Option<&Point3f>, max_dist: f32) -> f32 {
    let Some(y) = y else {
        return max_dist;
    };
    let d = q - y;
    // As the indices compute it: `(dx² + dy²) + dz²` in `f32`.
    let d2 = (d.x * d.x + d.y * d.y) + d.z * d.z;
    let r = d2.sqrt().next_up().next_up();
    if r.is_finite() && r < max_dist {
        r
    } else {
        max_dist
    }
}

/// Whether the point with entry `e`, now queried at `q`, certainly has no target point within
/// `max_dist` (a margin covers the rounding of `f32` distances).
#[inline]
pub(crate) fn skip(e: &(Point3f, f32), q: &Point3f, max_dist: f32) -> bool {
    let (q0, clearance) = e;
    *clearance > 0.0 && (q - q0).norm() + max_dist * (1.0 + 1e-5) + 1e-7 < *clearance
}

/// Updates entry `e` after a search at `q` within `max_dist`: `matched`, or, when nothing was within
/// `max_dist`, the clearance from a search within the wider bound (`wider`: its squared distance).
#[inline]
pub(crate) fn record(
    e: &mut (Point3f, f32),
    q: Point3f,
    matched: bool,
    wider: impl FnOnce(f32) -> Option<f32>,
    max_dist: f32,
) {
    let far = FAR * max_dist;
    e.0 = q;
    e.1 = if matched {
        0.0
    } else {
        wider(far).map_or(far, f32::sqrt)
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_skipped_only_while_it_cannot_have_reached_the_bound() {
        let mut e = (Point3f::origin(), 0.0);
        let q0 = Point3f::new(0.0, 0.0, 0.0);
        // Nearest target point 0.05 away, bound 0.01: 0.04 of room.
        record(&mut e, q0, false, |_| Some(0.05f32 * 0.05), 0.01);
        assert!((e.1 - 0.05).abs() < 1e-7);
        assert!(skip(&e, &Point3f::new(0.039, 0.0, 0.0), 0.01));
        assert!(!skip(&e, &Point3f::new(0.0, 0.0401, 0.0), 0.01));
        // Nothing within the wider bound: the clearance is that bound.
        record(&mut e, q0, false, |_| None, 0.01);
        assert!((e.1 - 0.04).abs() < 1e-7);
        // A matched point is always searched.
        record(&mut e, q0, true, |_| None, 0.01);
        assert!(!skip(&e, &q0, 0.01));
    }
}
