//! The per-voxel accumulator shared by the in-memory [`voxel_downsample`](crate::voxel_downsample)
//! and the streaming [`VoxelStream`](crate::VoxelStream): which cell a point falls in, the `f64` sums
//! of one voxel's points, and the averaged cloud built from them. Both paths add a voxel's points in
//! point order and finish them in cell order, so they give the same bytes.

use cellscan_cloud::{Attributes, PointCloud};
use cellscan_geom::{Point3, Point3f, Vec3f};

/// The voxel of `p` as `f64` cell numbers per axis: `floor((p - o) / s)`, as Open3D computes it.
#[inline(always)]
pub(crate) fn cell_of(p: &Point3f, origin: &Point3, s: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| ((f64::from(p[k]) - origin[k]) / s).floor())
}

/// The sums of the points of one voxel, added in point order.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct VoxelMean {
    position: [f64; 3],
    normal: [f64; 3],
    color: [f64; 3],
    intensity: f64,
    first_normal: [f32; 3],
    count: u32,
}

impl VoxelMean {
    /// Adds point `i` of `cloud`, with whatever attributes the cloud carries.
    #[inline(always)]
    pub(crate) fn add(&mut self, cloud: &PointCloud, i: usize) {
        let add3 = |sum: &mut [f64; 3], v: [f32; 3]| {
            for k in 0..3 {
                sum[k] += f64::from(v[k]);
            }
        };
        if let Some(p) = cloud.positions.get(i) {
            add3(&mut self.position, p.coords.into());
        }
        if let Some(n) = cloud.normals.as_ref().and_then(|n| n.get(i)) {
            if self.count == 0 {
                self.first_normal = (*n).into();
            }
            add3(&mut self.normal, (*n).into());
        }
        if let Some(c) = cloud.colors.as_ref().and_then(|c| c.get(i)) {
            add3(&mut self.color, *c);
        }
        if let Some(v) = cloud.intensities.as_ref().and_then(|v| v.get(i)) {
            self.intensity += f64::from(*v);
        }
        self.count += 1;
    }

    fn mean3(&self, sum: &[f64; 3]) -> [f32; 3] {
        let inv = 1.0 / f64::from(self.count.max(1));
        sum.map(|s| (s * inv) as f32)
    }

    /// The mean position.
    pub(crate) fn position(&self) -> Point3f {
        Point3f::from(self.mean3(&self.position))
    }

    /// The re-normalised mean normal, or the first point's normal when they cancel out.
    pub(crate) fn normal(&self) -> Vec3f {
        let m = Vec3f::from(self.mean3(&self.normal));
        let norm = m.norm();
        if norm > 0.0 && norm.is_finite() {
            m / norm
        } else {
            Vec3f::from(self.first_normal)
        }
    }

    /// The mean color.
    pub(crate) fn color(&self) -> [f32; 3] {
        self.mean3(&self.color)
    }

    /// The mean intensity.
    pub(crate) fn intensity(&self) -> f32 {
        (self.intensity / f64::from(self.count.max(1))) as f32
    }
}

/// The downsampled cloud, one point per finished voxel, in the order they are pushed. Covariances
/// and curvatures are never carried (they describe the old neighbourhoods).
pub(crate) struct VoxelCloud {
    cloud: PointCloud,
}

impl VoxelCloud {
    /// An empty output with the attributes of the input (`attributes`), room for `capacity` voxels.
    pub(crate) fn new(attributes: Attributes, capacity: usize) -> Self {
        Self {
            cloud: PointCloud {
                positions: Vec::with_capacity(capacity),
                normals: attributes.normals.then(|| Vec::with_capacity(capacity)),
                colors: attributes.colors.then(|| Vec::with_capacity(capacity)),
                intensities: attributes.intensities.then(|| Vec::with_capacity(capacity)),
                covariances: None,
                curvatures: None,
            },
        }
    }

    /// Appends the average of one voxel.
    #[inline]
    pub(crate) fn push(&mut self, m: &VoxelMean) {
        let c = &mut self.cloud;
        c.positions.push(m.position());
        if let Some(v) = &mut c.normals {
            v.push(m.normal());
        }
        if let Some(v) = &mut c.colors {
            v.push(m.color());
        }
        if let Some(v) = &mut c.intensities {
            v.push(m.intensity());
        }
    }

    /// The cloud.
    pub(crate) fn finish(self) -> PointCloud {
        self.cloud
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn means_and_fallback_normal() {
        let cloud = PointCloud {
            positions: vec![Point3f::new(0.0, 1.0, 2.0), Point3f::new(1.0, 2.0, 4.0)],
            normals: Some(vec![Vec3f::z(), -Vec3f::z()]),
            colors: Some(vec![[1.0, 0.0, 0.5], [0.0, 0.0, 0.5]]),
            intensities: Some(vec![1.0, 2.0]),
            ..PointCloud::default()
        };
        let mut m = VoxelMean::default();
        m.add(&cloud, 0);
        m.add(&cloud, 1);
        assert_eq!(m.position(), Point3f::new(0.5, 1.5, 3.0));
        // The normals cancel out: the first point's is kept.
        assert_eq!(m.normal(), Vec3f::z());
        assert_eq!(m.color(), [0.5, 0.0, 0.5]);
        assert_eq!(m.intensity(), 1.5);
        let mut out = VoxelCloud::new(cloud.attributes(), 1);
        out.push(&m);
        let out = out.finish();
        assert_eq!(out.len(), 1);
        assert!(out.covariances.is_none() && out.intensities == Some(vec![1.5]));
        assert_eq!(
            cell_of(&Point3f::new(-0.1, 0.0, 2.5), &Point3::origin(), 1.0),
            [-1.0, 0.0, 2.0]
        );
    }
}
