//! Streaming voxel-average downsampling: the points come in chunks (a big file read a piece at a
//! time) and only one running sum per occupied voxel is held, never the whole cloud.
//!
//! The result is the same, bit for bit, as [`voxel_downsample`](crate::voxel_downsample) on the
//! whole cloud: the same cells ([`cell_of`]), the same sums ([`VoxelMean`], a voxel's points added
//! in stream order, which is point order), the voxels finished in the same order (z, then y, then x
//! cell), and the same grid checks at the end.

use crate::voxel_downsample::{VoxelDownsampleParams, grid_dims, grid_origin};
use crate::voxel_mean::{VoxelCloud, VoxelMean, cell_of};
use crate::{Error, check};
use cellscan_cloud::{Attributes, PointCloud};
use cellscan_geom::Point3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

const STEP: &str = "voxel_downsample";

/// A voxel's cell numbers, ordered z first, then y, then x (the in-memory key order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Cell([i64; 3]);

impl Hash for Cell {
    fn hash<H: Hasher>(&self, state: &mut H) {
        for c in self.0 {
            state.write_u64(c as u64);
        }
    }
}

impl Cell {
    fn order_key(&self) -> (i64, i64, i64) {
        (self.0[2], self.0[1], self.0[0])
    }
}

/// A multiply-rotate hash for cell numbers (SipHash's resistance to chosen keys is not needed for
/// coordinates, and it is several times slower per insert).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0 ^ (self.0 >> 29)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Voxel-average downsampling of a cloud that arrives in chunks: [`add`](Self::add) each chunk in
/// order, then [`finish`](Self::finish).
///
/// # Example
/// ```
/// use cellscan_cloud::PointCloud;
/// use cellscan_filter::{VoxelDownsampleParams, VoxelStream, voxel_downsample};
/// use cellscan_geom::Point3f;
/// let points: Vec<Point3f> = (0..100).map(|i| Point3f::new(i as f32 * 0.01, 0.0, 0.0)).collect();
/// let params = VoxelDownsampleParams { voxel_size_m: 0.1, ..Default::default() };
/// let mut stream = VoxelStream::new(&params, None).unwrap();
/// for chunk in points.chunks(30) {
///     stream.add(&PointCloud::from_positions(chunk.to_vec())).unwrap();
/// }
/// let whole = voxel_downsample(&PointCloud::from_positions(points), &params).unwrap();
/// assert_eq!(stream.finish().unwrap(), whole);
/// ```
pub struct VoxelStream {
    params: VoxelDownsampleParams,
    origin: Point3,
    slots: HashMap<Cell, u32, BuildHasherDefault<CellHasher>>,
    cells: Vec<Cell>,
    means: Vec<VoxelMean>,
    attributes: Option<Attributes>,
    lo: [f32; 3],
    hi: [f32; 3],
    points: u64,
    scratch: Vec<Cell>,
}

impl VoxelStream {
    /// A stream with `params`; an anchor at the minimum bound
    /// ([`VoxelAnchor::MinBound`](crate::VoxelAnchor::MinBound)) needs that bound (`min_bound`, the
    /// per-axis minimum of the whole cloud, found by a first pass).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a voxel size that is not finite and positive, or an anchor
    /// that is not finite or needs the missing bound.
    pub fn new(params: &VoxelDownsampleParams, min_bound: Option<Point3>) -> Result<Self, Error> {
        check::positive(STEP, "voxel_size_m", params.voxel_size_m)?;
        let origin = grid_origin(params, min_bound, STEP)?;
        Ok(Self {
            params: *params,
            origin,
            slots: HashMap::default(),
            cells: Vec::new(),
            means: Vec::new(),
            attributes: None,
            lo: [f32::INFINITY; 3],
            hi: [f32::NEG_INFINITY; 3],
            points: 0,
            scratch: Vec::new(),
        })
    }

    /// Points added so far.
    pub fn points(&self) -> u64 {
        self.points
    }

    /// Voxels occupied so far.
    pub fn voxels(&self) -> usize {
        self.means.len()
    }

    /// Adds the next chunk of points (any size; an empty chunk is skipped).
    ///
    /// # Errors
    /// [`Error::NonFinite`] (its index counted from the stream's first point), [`Error::Cloud`] for
    /// attributes of the wrong length, [`Error::AttributeMismatch`] when the chunk carries other
    /// attributes than the first, [`Error::InvalidParameter`] past 2^32 - 1 points.
    pub fn add(&mut self, chunk: &PointCloud) -> Result<(), Error> {
        if chunk.is_empty() {
            return Ok(());
        }
        check::valid(chunk, STEP)?;
        check::finite(chunk, STEP).map_err(|e| match e {
            Error::NonFinite { index, x, y, z, .. } => Error::NonFinite {
                step: STEP,
                index: index.saturating_add(self.points as usize),
                x,
                y,
                z,
            },
            other => other,
        })?;
        let total = self.points + chunk.len() as u64;
        if u32::try_from(total).is_err() {
            return Err(Error::InvalidParameter {
                step: STEP,
                name: "points",
                value: total as f64,
                reason: "a cloud holds at most 2^32 - 1 points (indices are u32)",
            });
        }
        let mut attributes = chunk.attributes();
        attributes.covariances = false;
        attributes.curvatures = false;
        match self.attributes {
            None => self.attributes = Some(attributes),
            Some(a) if a == attributes => {}
            Some(_) => {
                return Err(Error::AttributeMismatch {
                    step: STEP,
                    first_point: self.points,
                });
            }
        }
        let (origin, s) = (self.origin, self.params.voxel_size_m);
        chunk
            .positions
            .par_iter()
            .map(|p| Cell(cell_of(p, &origin, s).map(|c| c as i64)))
            .collect_into_vec(&mut self.scratch);
        for p in &chunk.positions {
            for k in 0..3 {
                self.lo[k] = self.lo[k].min(p[k]);
                self.hi[k] = self.hi[k].max(p[k]);
            }
        }
        // Scans are ordered (a scanner's column, a camera's row): consecutive points mostly share a
        // voxel, so the last cell's slot is kept and the hash map is asked only when the cell changes.
        let mut last: Option<(Cell, u32)> = None;
        for (i, cell) in self.scratch.iter().enumerate() {
            let slot = match last {
                Some((c, slot)) if c == *cell => slot,
                _ => {
                    let next = self.means.len() as u32;
                    let slot = *self.slots.entry(*cell).or_insert(next);
                    if slot == next {
                        self.cells.push(*cell);
                        self.means.push(VoxelMean::default());
                    }
                    last = Some((*cell, slot));
                    slot
                }
            };
            if let Some(m) = self.means.get_mut(slot as usize) {
                m.add(chunk, i);
            }
        }
        self.points = total;
        Ok(())
    }

    /// The downsampled cloud: one point per occupied voxel, in the order of
    /// [`voxel_downsample`](crate::voxel_downsample).
    ///
    /// # Errors
    /// [`Error::EmptyCloud`] when no point was added, [`Error::GridOverflow`] as
    /// [`voxel_downsample`](crate::voxel_downsample).
    pub fn finish(self) -> Result<PointCloud, Error> {
        let Some(attributes) = self.attributes else {
            return Err(Error::EmptyCloud { step: STEP });
        };
        let f = |v: [f32; 3]| Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
        let s = self.params.voxel_size_m;
        grid_dims(f(self.lo), f(self.hi), &self.origin, s, STEP)?;
        drop(self.slots);
        let mut order: Vec<u32> = (0..self.means.len() as u32).collect();
        let cells = &self.cells;
        order.par_sort_unstable_by_key(|&v| cells[v as usize].order_key());
        let mut out = VoxelCloud::new(attributes, order.len());
        for v in order {
            out.push(&self.means[v as usize]);
        }
        Ok(out.finish())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::with_threads;
    use crate::{VoxelAnchor, voxel_downsample};
    use cellscan_geom::{Point3f, Vec3f};

    fn cloud(n: usize, seed: u64) -> PointCloud {
        let mut g = crate::rng::SplitMix64::new(seed);
        let mut f = || (g.next_u64() >> 40) as f32 / (1u64 << 24) as f32 - 0.3;
        let positions: Vec<Point3f> = (0..n).map(|_| Point3f::new(f(), f(), f())).collect();
        let normals = (0..n)
            .map(|i| Vec3f::new(1.0, (i % 7) as f32 - 3.0, 0.5).normalize())
            .collect();
        PointCloud {
            positions,
            normals: Some(normals),
            colors: Some((0..n).map(|i| [(i % 255) as f32 / 255.0; 3]).collect()),
            intensities: Some((0..n).map(|i| i as f32).collect()),
            ..PointCloud::default()
        }
    }

    fn chunks(c: &PointCloud, size: usize) -> Vec<PointCloud> {
        (0..c.len())
            .step_by(size)
            .map(|a| {
                let idx: Vec<u32> = (a as u32..(a + size).min(c.len()) as u32).collect();
                c.select(&idx).unwrap()
            })
            .collect()
    }

    #[test]
    fn same_as_in_memory_for_every_anchor_and_chunking() {
        let c = cloud(30_000, 5);
        let min = crate::voxel_downsample::bounds(&c.positions).0;
        for anchor in [
            VoxelAnchor::FrameOrigin,
            VoxelAnchor::MinBound,
            VoxelAnchor::Point(Point3::new(0.013, -0.2, 0.7)),
        ] {
            let params = VoxelDownsampleParams {
                voxel_size_m: 0.037,
                anchor,
            };
            let whole = voxel_downsample(&c, &params).unwrap();
            // 30k points in a 1 m cube of 0.037 m voxels: most of the 27^3 cells are hit.
            assert!(whole.len() > 10_000 && whole.len() < 28 * 28 * 28);
            for (size, threads) in [(1, 1), (977, 2), (30_000, 1)] {
                let streamed = with_threads(threads, || {
                    let mut s = VoxelStream::new(&params, Some(min)).unwrap();
                    for ch in chunks(&c, size) {
                        s.add(&ch).unwrap();
                    }
                    assert_eq!(s.points(), 30_000);
                    assert_eq!(s.voxels(), whole.len());
                    s.finish().unwrap()
                });
                assert_eq!(streamed, whole, "{anchor:?}, chunks of {size}");
            }
        }
    }

    #[test]
    fn bad_streams_are_errors() {
        let params = VoxelDownsampleParams::default();
        assert!(matches!(
            VoxelStream::new(&params, None).unwrap().finish(),
            Err(Error::EmptyCloud { .. })
        ));
        let o3d = VoxelDownsampleParams {
            anchor: VoxelAnchor::MinBound,
            ..params
        };
        assert!(matches!(
            VoxelStream::new(&o3d, None),
            Err(Error::InvalidParameter { name: "anchor", .. })
        ));
        let zero = VoxelDownsampleParams {
            voxel_size_m: 0.0,
            ..params
        };
        assert!(VoxelStream::new(&zero, None).is_err());
        let mut s = VoxelStream::new(&params, None).unwrap();
        s.add(&cloud(10, 1)).unwrap();
        let nan =
            PointCloud::from_positions(vec![Point3f::origin(), Point3f::new(0.0, f32::NAN, 0.0)]);
        assert!(matches!(
            s.add(&nan),
            Err(Error::NonFinite { index: 11, .. })
        ));
        assert!(matches!(
            s.add(&PointCloud::from_positions(vec![Point3f::origin()])),
            Err(Error::AttributeMismatch {
                first_point: 10,
                ..
            })
        ));
        let mut far = VoxelStream::new(
            &VoxelDownsampleParams {
                voxel_size_m: 1e-7,
                ..params
            },
            None,
        )
        .unwrap();
        far.add(&PointCloud::from_positions(vec![
            Point3f::new(-1e3, 0.0, 0.0),
            Point3f::new(1e3, 1e3, 1e3),
        ]))
        .unwrap();
        assert!(matches!(far.finish(), Err(Error::GridOverflow { .. })));
    }
}
