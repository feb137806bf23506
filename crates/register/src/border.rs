//! Where a cloud ends: each point's one-sidedness, the offset along the surface of its `k` nearest
//! neighbours' centroid, `|(I − n nᵀ)(c − p)| / mean |q − p|`.
//!
//! Inside a uniformly sampled surface the centroid sits on the point (the ratio is noise, about
//! `0.75 / √k`); on a straight border the neighbourhood is a half disc and the ratio is `(4/3π) / (2/3)
//! ≈ 0.64`. cellscan ICP's finest stage drops the pairs whose target point is on the border
//! ([`crate::CellscanParams::border_ratio`]): a source point that lies beyond the target's edge (the
//! part of one view the other does not see) has the edge as its nearest point, and its pull is the
//! bias of partial overlaps, which no kernel fully removes at the finest bound.

use crate::Prepared;
use cellscan_cloud::{KnnLists, Neighbor, SpatialIndex};
use cellscan_geom::{Point3f, Vec3};
use rayon::prelude::*;

/// The one-sidedness ratio of every point of `prepared` (normals needed; 0 without them or for a
/// point with no other neighbour), each point's `k` nearest searched in its index.
pub(crate) fn one_sidedness(prepared: &Prepared, k: usize) -> Vec<f32> {
    let k = k.min(prepared.cloud.len()).max(2);
    ratios(prepared, |_, p, out| {
        prepared.index.knn_within(p, k, f32::INFINITY, out)
    })
}

/// [`one_sidedness`] from each point's first `k` neighbours in `lists` (built from `prepared`).
pub(crate) fn one_sidedness_from_lists(
    prepared: &Prepared,
    lists: &KnnLists,
    k: usize,
) -> Vec<f32> {
    if lists.len() != prepared.cloud.len() {
        return vec![0.0; prepared.cloud.len()];
    }
    let k = k.min(prepared.cloud.len()).max(2);
    ratios(prepared, |i, _, out| {
        out.clear();
        out.extend_from_slice(lists.of(i, k));
    })
}

/// Each point's ratio, its neighbours written into the buffer by `neighbours(i, p, buffer)`.
fn ratios(
    prepared: &Prepared,
    neighbours: impl Fn(usize, &Point3f, &mut Vec<Neighbor>) + Sync,
) -> Vec<f32> {
    let (cloud, normals) = (
        &prepared.cloud,
        prepared.cloud.normals.as_deref().unwrap_or(&[]),
    );
    if normals.len() != cloud.len() {
        return vec![0.0; cloud.len()];
    }
    cloud
        .positions
        .par_iter()
        .zip(normals.par_iter())
        .enumerate()
        .map_init(Vec::new, |out, (i, (p, n))| {
            neighbours(i, p, out);
            if out.len() < 2 {
                return 0.0;
            }
            let p = p.coords.cast::<f64>();
            let (mut c, mut spread) = (Vec3::zeros(), 0.0);
            for q in out.iter() {
                let q = cloud.positions[q.index as usize].coords.cast::<f64>();
                c += q;
                spread += (q - p).norm();
            }
            let m = out.len() as f64;
            let (d, spread) = (c / m - p, spread / (m - 1.0));
            let n = n.cast::<f64>();
            let along = d - n * n.dot(&d);
            if spread > 0.0 {
                (along.norm() / spread) as f32
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cellscan_cloud::{Attributes, PointCloud};
    use cellscan_geom::Point3f;

    #[test]
    fn the_edge_of_a_grid_is_one_sided_and_its_middle_is_not() {
        let pts = (0..1600)
            .map(|i| Point3f::new((i % 40) as f32 * 1e-3, (i / 40) as f32 * 1e-3, 0.0))
            .collect();
        let needs = Attributes {
            normals: true,
            ..Attributes::default()
        };
        let p = Prepared::with_attributes(
            PointCloud::from_positions(pts),
            needs,
            true,
            &crate::PrepareParams::default(),
        )
        .unwrap();
        let r = one_sidedness(&p, 40);
        // The middle of the grid and the middle of its left edge.
        let (middle, edge) = (r[20 * 40 + 20], r[20 * 40]);
        // (A grid's 40 nearest are not symmetric: ties at the 40th distance are cut arbitrarily.)
        assert!(middle < 0.15, "{middle}");
        assert!(edge > 0.5, "{edge}");
        let border = r.iter().filter(|&&x| x > 0.3).count();
        // The outer one or two rings of the 40 x 40 grid.
        assert!((150..=320).contains(&border), "{border}");
    }
}
