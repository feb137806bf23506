//! Voxel-average downsampling: one point per occupied voxel, at the mean of the points in it.
//!
//! Sort-based rather than hashed: each point gets a `u64` voxel key (in parallel), the
//! `(key, index)` pairs are sorted, and each run of equal keys is reduced to its mean. The output is
//! therefore deterministic and ordered by voxel key (x fastest, then y, then z), whatever the thread count.

use crate::voxel_mean::{VoxelCloud, VoxelMean, cell_of};
use crate::{Error, check};
use cellscan_cloud::PointCloud;
use cellscan_geom::{Point3, Point3f};
use rayon::prelude::*;

const STEP: &str = "voxel_downsample";

/// Where the voxel grid is anchored: the cells are `[o + i·s, o + (i+1)·s)` per axis for an origin `o`
/// and the voxel size `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VoxelAnchor {
    /// `o` is the origin of the cloud's frame: cell boundaries at integer multiples of the voxel size,
    /// so two clouds in the same frame share one grid (PCL `VoxelGrid` does the same).
    FrameOrigin,
    /// `o = min_bound - s/2`, the cloud's minimum corner less half a voxel, as Open3D's
    /// `voxel_down_sample` does: the voxel counts then match Open3D's one to one.
    MinBound,
    /// `o` is this point (metres, in the cloud's frame).
    Point(Point3),
}

/// Parameters of [`voxel_downsample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelDownsampleParams {
    /// Voxel edge length in metres. Default 0.002 (2 mm).
    pub voxel_size_m: f64,
    /// Where the grid is anchored. Default [`VoxelAnchor::FrameOrigin`].
    pub anchor: VoxelAnchor,
}

impl Default for VoxelDownsampleParams {
    fn default() -> Self {
        Self {
            voxel_size_m: 0.002,
            anchor: VoxelAnchor::FrameOrigin,
        }
    }
}

/// One point per occupied voxel at the mean of its points.
///
/// Attributes: normals are averaged and re-normalised (a voxel whose normals cancel out keeps the
/// normal of its first point), colors and intensities are averaged; covariances and curvatures are
/// dropped (they describe the old neighbourhoods: estimate them again). Sums are `f64`, taken in
/// point order within each voxel. The voxel of `p` is `floor((p - o) / s)` per axis, computed in `f64`
/// exactly as Open3D does.
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::NonFinite`], [`Error::InvalidParameter`] for a voxel size that is not
/// finite and positive, [`Error::GridOverflow`] when the grid would need more cells than a `u64` key holds.
///
/// # Example
/// ```
/// use cellscan_cloud::PointCloud;
/// use cellscan_filter::{VoxelDownsampleParams, voxel_downsample};
/// use cellscan_geom::Point3f;
/// let cloud = PointCloud::from_positions(vec![Point3f::new(0.1, 0.1, 0.1), Point3f::new(0.3, 0.3, 0.3)]);
/// let params = VoxelDownsampleParams { voxel_size_m: 1.0, ..Default::default() };
/// let out = voxel_downsample(&cloud, &params).unwrap();
/// assert_eq!(out.positions, vec![Point3f::new(0.2, 0.2, 0.2)]);
/// ```
pub fn voxel_downsample(
    cloud: &PointCloud,
    params: &VoxelDownsampleParams,
) -> Result<PointCloud, Error> {
    let runs = voxel_runs(cloud, params, STEP)?;
    Ok(reduce_runs(cloud, &runs))
}

/// Point indices sorted by voxel, and where each voxel's run starts (with a final end sentinel).
pub(crate) struct VoxelRuns {
    /// Point indices, grouped by voxel (voxels in key order, points in index order inside a voxel).
    pub order: Vec<u32>,
    /// `order[starts[v]..starts[v + 1]]` are the points of voxel `v`.
    pub starts: Vec<usize>,
}

/// Groups the points of `cloud` by voxel.
pub(crate) fn voxel_runs(
    cloud: &PointCloud,
    params: &VoxelDownsampleParams,
    step: &'static str,
) -> Result<VoxelRuns, Error> {
    check::cloud(cloud, step)?;
    let s = params.voxel_size_m;
    check::positive(step, "voxel_size_m", s)?;
    let (min, max) = bounds(&cloud.positions);
    let origin = grid_origin(params, Some(min), step)?;
    let (lo, dims) = grid_dims(min, max, &origin, s, step)?;
    let mut keyed: Vec<(u64, u32)> = cloud
        .positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let mut ix = [0u64; 3];
            let cells = cell_of(p, &origin, s);
            for k in 0..3 {
                // Rounding is monotone, so min <= p <= max gives lo <= cell(p) <= hi.
                let c = cells[k] as i64 - lo[k];
                ix[k] = (c.max(0) as u64).min(dims[k] - 1);
            }
            (ix[0] + dims[0] * (ix[1] + dims[1] * ix[2]), i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    let mut starts = Vec::with_capacity(keyed.len() / 4 + 2);
    starts.push(0);
    for i in 1..keyed.len() {
        if keyed[i].0 != keyed[i - 1].0 {
            starts.push(i);
        }
    }
    starts.push(keyed.len());
    let order = keyed.into_par_iter().map(|(_, i)| i).collect();
    Ok(VoxelRuns { order, starts })
}

/// The grid's origin `o` for `params.anchor`; [`VoxelAnchor::MinBound`] needs the cloud's minimum
/// corner `min` (per-axis minimum of the `f32` coordinates).
pub(crate) fn grid_origin(
    params: &VoxelDownsampleParams,
    min: Option<Point3>,
    step: &'static str,
) -> Result<Point3, Error> {
    let origin = match (params.anchor, min) {
        (VoxelAnchor::FrameOrigin, _) => Point3::origin(),
        (VoxelAnchor::MinBound, Some(min)) => {
            Point3::from(min.coords - nalgebra::Vector3::repeat(0.5 * params.voxel_size_m))
        }
        (VoxelAnchor::MinBound, None) => {
            return Err(Error::InvalidParameter {
                step,
                name: "anchor",
                value: f64::NAN,
                reason: "a grid anchored at the minimum bound needs the bound before the points",
            });
        }
        (VoxelAnchor::Point(o), _) => o,
    };
    if !(origin.x.is_finite() && origin.y.is_finite() && origin.z.is_finite()) {
        return Err(Error::InvalidParameter {
            step,
            name: "anchor",
            value: f64::NAN,
            reason: "the anchor point must be finite",
        });
    }
    Ok(origin)
}

/// The lowest cell and the cells per axis of the grid from `origin` that covers `[min, max]`; each
/// must fit an `i64` and their product a `u64`.
///
/// # Errors
/// [`Error::GridOverflow`].
pub(crate) fn grid_dims(
    min: Point3,
    max: Point3,
    origin: &Point3,
    s: f64,
    step: &'static str,
) -> Result<([i64; 3], [u64; 3]), Error> {
    let cell = |v: f64, k: usize| ((v - origin[k]) / s).floor();
    const LIMIT: f64 = 4.0e18; // < 2^62, so the subtraction below cannot overflow i64
    let mut lo = [0i64; 3];
    let mut dims = [0u64; 3];
    let mut cells = [0f64; 3];
    for k in 0..3 {
        let (a, b) = (cell(min[k], k), cell(max[k], k));
        cells[k] = b - a + 1.0;
        if !(a.abs() < LIMIT && b.abs() < LIMIT) {
            return Err(overflow(step, s, min, max, cells));
        }
        lo[k] = a as i64;
        dims[k] = (b as i64 - a as i64 + 1) as u64;
    }
    let total = dims[0]
        .checked_mul(dims[1])
        .and_then(|d| d.checked_mul(dims[2]));
    if total.is_none() {
        return Err(overflow(step, s, min, max, cells));
    }
    Ok((lo, dims))
}

fn overflow(step: &'static str, s: f64, min: Point3, max: Point3, cells: [f64; 3]) -> Error {
    Error::GridOverflow {
        step,
        voxel_size_m: s,
        extent_m: [max.x - min.x, max.y - min.y, max.z - min.z],
        cells_per_axis: cells,
    }
}

/// Per-axis minimum and maximum, in `f64` (exact: min and max are associative).
pub(crate) fn bounds(points: &[Point3f]) -> (Point3, Point3) {
    let (lo, hi) = points
        .par_iter()
        .fold(
            || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(mut lo, mut hi), p| {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
                (lo, hi)
            },
        )
        .reduce(
            || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(mut lo, mut hi), (l, h)| {
                for k in 0..3 {
                    lo[k] = lo[k].min(l[k]);
                    hi[k] = hi[k].max(h[k]);
                }
                (lo, hi)
            },
        );
    let f = |v: [f32; 3]| Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
    (f(lo), f(hi))
}

/// One output point per run, through the accumulator the streaming path uses; runs are reduced in
/// parallel a block at a time, so only a block of sums is held beside the output.
fn reduce_runs(cloud: &PointCloud, runs: &VoxelRuns) -> PointCloud {
    const BLOCK: usize = 1 << 16;
    let n_voxels = runs.starts.len() - 1;
    let mut out = VoxelCloud::new(cloud.attributes(), n_voxels);
    let mut block = Vec::with_capacity(BLOCK.min(n_voxels));
    for first in (0..n_voxels).step_by(BLOCK) {
        (first..(first + BLOCK).min(n_voxels))
            .into_par_iter()
            .map(|v| {
                let mut m = VoxelMean::default();
                for &i in &runs.order[runs.starts[v]..runs.starts[v + 1]] {
                    m.add(cloud, i as usize);
                }
                m
            })
            .collect_into_vec(&mut block);
        for m in &block {
            out.push(m);
        }
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::with_threads;
    use cellscan_geom::Vec3f;

    fn params(s: f64, anchor: VoxelAnchor) -> VoxelDownsampleParams {
        VoxelDownsampleParams {
            voxel_size_m: s,
            anchor,
        }
    }

    #[test]
    fn averages_points_normals_colors_per_voxel() {
        // Voxels of 1 m anchored at the frame origin: (0.2, 0.2, 0.2) and (0.4, 0.6, 0.2) share
        // cell (0,0,0); (1.5, 0.5, 0.5) is alone in cell (1,0,0); (-0.5, 0, 0) is in cell (-1,0,0).
        let cloud = PointCloud {
            positions: vec![
                Point3f::new(0.2, 0.2, 0.2),
                Point3f::new(1.5, 0.5, 0.5),
                Point3f::new(0.4, 0.6, 0.2),
                Point3f::new(-0.5, 0.0, 0.0),
            ],
            normals: Some(vec![Vec3f::x(), Vec3f::z(), Vec3f::y(), Vec3f::z()]),
            colors: Some(vec![[1.0, 0.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0], [0.0; 3]]),
            intensities: Some(vec![2.0, 5.0, 4.0, 1.0]),
            curvatures: Some(vec![0.0; 4]),
            ..PointCloud::default()
        };
        let out = voxel_downsample(&cloud, &params(1.0, VoxelAnchor::FrameOrigin)).unwrap();
        // Key order: x fastest, so cell -1 first, then 0, then 1.
        assert_eq!(out.len(), 3);
        assert_eq!(out.positions[0], Point3f::new(-0.5, 0.0, 0.0));
        assert!((out.positions[1] - Point3f::new(0.3, 0.4, 0.2)).norm() < 1e-6);
        assert_eq!(out.positions[2], Point3f::new(1.5, 0.5, 0.5));
        let n = out.normals.as_ref().unwrap()[1];
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((n - Vec3f::new(h, h, 0.0)).norm() < 1e-6);
        assert_eq!(out.colors.as_ref().unwrap()[1], [0.5, 0.5, 0.0]);
        assert_eq!(out.intensities.as_ref().unwrap(), &vec![1.0, 3.0, 5.0]);
        assert!(out.curvatures.is_none());
        out.validate().unwrap();
    }

    #[test]
    fn min_bound_anchor_shifts_the_grid() {
        // Points 0.0, 0.9, 1.1 on x with 1 m voxels. Frame origin: cells 0, 0, 1 -> 2 voxels.
        // Min bound: o = -0.5 -> cells floor(0.5)=0, floor(1.4)=1, floor(1.6)=1 -> 2 voxels, grouped
        // differently: {0.0} and {0.9, 1.1}.
        let cloud = PointCloud::from_positions(
            [0.0f32, 0.9, 1.1]
                .iter()
                .map(|&x| Point3f::new(x, 0.0, 0.0))
                .collect(),
        );
        let a = voxel_downsample(&cloud, &params(1.0, VoxelAnchor::FrameOrigin)).unwrap();
        assert!((a.positions[0].x - 0.45).abs() < 1e-6 && a.positions[1].x == 1.1);
        let b = voxel_downsample(&cloud, &params(1.0, VoxelAnchor::MinBound)).unwrap();
        assert!(b.positions[0].x == 0.0 && (b.positions[1].x - 1.0).abs() < 1e-6);
        let c = voxel_downsample(
            &cloud,
            &params(1.0, VoxelAnchor::Point(Point3::new(0.95, 0.0, 0.0))),
        )
        .unwrap();
        assert_eq!(c.len(), 2);
        assert!((c.positions[0].x - 0.45).abs() < 1e-6);
    }

    #[test]
    fn bad_input_is_an_error() {
        let cloud = PointCloud::from_positions(vec![
            Point3f::new(-1e3, 0.0, 0.0),
            Point3f::new(1e3, 1e3, 1e3),
        ]);
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                voxel_downsample(&cloud, &params(s, VoxelAnchor::FrameOrigin)),
                Err(Error::InvalidParameter {
                    name: "voxel_size_m",
                    ..
                })
            ));
        }
        // 2e3 m / 1e-7 m = 2e10 cells per axis: 8e30 cells do not fit a u64.
        assert!(matches!(
            voxel_downsample(&cloud, &params(1e-7, VoxelAnchor::FrameOrigin)),
            Err(Error::GridOverflow { .. })
        ));
        // Per-axis overflow of i64.
        assert!(matches!(
            voxel_downsample(&cloud, &params(1e-300, VoxelAnchor::MinBound)),
            Err(Error::GridOverflow { .. })
        ));
        assert!(matches!(
            voxel_downsample(&PointCloud::default(), &VoxelDownsampleParams::default()),
            Err(Error::EmptyCloud { .. })
        ));
        let nan =
            PointCloud::from_positions(vec![Point3f::origin(), Point3f::new(f32::NAN, 0.0, 0.0)]);
        assert!(matches!(
            voxel_downsample(&nan, &VoxelDownsampleParams::default()),
            Err(Error::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn same_output_for_one_and_two_threads() {
        let mut g = crate::rng::SplitMix64::new(3);
        let mut f = || (g.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        let cloud = PointCloud {
            positions: (0..20_000).map(|_| Point3f::new(f(), f(), f())).collect(),
            colors: Some((0..20_000).map(|i| [i as f32 / 2e4; 3]).collect()),
            ..PointCloud::default()
        };
        let p = params(0.05, VoxelAnchor::MinBound);
        let one = with_threads(1, || voxel_downsample(&cloud, &p).unwrap());
        let two = with_threads(2, || voxel_downsample(&cloud, &p).unwrap());
        assert_eq!(one, two);
        assert!(
            one.len() > 6000 && one.len() <= 21 * 21 * 21,
            "{}",
            one.len()
        );
    }
}
