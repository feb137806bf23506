//! Per-view preprocessing in the camera frame: range crop (absolute, and relative to the view's
//! median range), the ray-plane filter (depth noise removed along the camera rays), voxel-average
//! downsampling, statistical outlier removal, and normals oriented to the camera origin (the
//! `cellscan filter` steps, plus the relative crop and the ray-plane filter).

use crate::{Error, Preprocess, RAY_PLANE_RADIUS_VOXELS};
use cellscan_cloud::{KdTree, PointCloud};
use cellscan_filter::{
    Neighborhood, NormalOrientation, NormalsParams, RangeCropParams, RayPlaneParams,
    StatisticalOutlierParams, VoxelAnchor, VoxelDownsampleParams, crop_range, estimate_normals,
    ray_plane_filter, statistical_outlier_removal, voxel_downsample,
};
use cellscan_geom::Point3;

/// Fewest points a view may keep after preprocessing.
pub const MIN_VIEW_POINTS: usize = 30;

fn filter_err(what: &str) -> impl Fn(cellscan_filter::Error) -> Error + '_ {
    move |source| Error::Filter {
        what: what.to_string(),
        source,
    }
}

fn index(cloud: &PointCloud, what: &str) -> Result<KdTree, Error> {
    KdTree::build(&cloud.positions).map_err(|_| Error::TooFewPoints {
        what: what.to_string(),
        points: cloud.len(),
        needed: MIN_VIEW_POINTS,
    })
}

/// Preprocesses one view's cloud (camera frame, metres): [`preprocess_points`], then normals
/// facing the camera. `what` names the view in errors (`view 2 (left)`); `voxel_m` overrides
/// `params.voxel_m` when the set gives none.
///
/// # Errors
/// As [`preprocess_points`], and [`Error::Filter`] when the normals cannot be estimated.
pub fn preprocess_view(
    cloud: &PointCloud,
    params: &Preprocess,
    default_voxel_m: Option<f64>,
    what: &str,
) -> Result<PointCloud, Error> {
    let mut cloud = preprocess_points(cloud, params, default_voxel_m, what)?;
    let tree = index(&cloud, what)?;
    let p = NormalsParams {
        neighborhood: Neighborhood::Knn {
            k: params.normals_k.min(cloud.len()),
        },
        orientation: NormalOrientation::TowardsViewpoint(Point3::origin()),
    };
    estimate_normals(&mut cloud, &tree, &p).map_err(filter_err(what))?;
    Ok(cloud)
}

/// The points of [`preprocess_view`]: the depth crop, the ray-plane filter, the voxel grid and the
/// outlier removal, no normals (for registration that estimates its own, as cellscan ICP's pyramids
/// do).
///
/// # Errors
/// [`Error::TooFewPoints`] when fewer than [`MIN_VIEW_POINTS`] points are left, [`Error::Filter`]
/// for a filter's error, [`Error::InvalidParameter`] for a `max_depth_ratio` under 1 or not finite.
pub fn preprocess_points(
    cloud: &PointCloud,
    params: &Preprocess,
    default_voxel_m: Option<f64>,
    what: &str,
) -> Result<PointCloud, Error> {
    let few = |c: &PointCloud| Error::TooFewPoints {
        what: what.to_string(),
        points: c.len(),
        needed: MIN_VIEW_POINTS,
    };
    let max_range_m = match params.max_depth_ratio {
        Some(ratio) if !(ratio.is_finite() && ratio >= 1.0) => {
            return Err(Error::InvalidParameter {
                name: "max_depth_ratio",
                reason: format!("{ratio} (need at least 1)"),
            });
        }
        Some(ratio) => params
            .max_depth_m
            .min(ratio * median_range_m(cloud, params)),
        None => params.max_depth_m,
    };
    let mut cloud = cloud.clone();
    if params.min_depth_m > 0.0 || max_range_m.is_finite() {
        let crop = RangeCropParams {
            sensor_in_cloud: Point3::origin(),
            min_range_m: params.min_depth_m,
            max_range_m,
        };
        let keep = crop_range(&cloud, &crop).map_err(filter_err(what))?;
        cloud = cloud.select(&keep).map_err(|_| few(&cloud))?;
    }
    let voxel_m = params.voxel_m.or(default_voxel_m);
    if let Some(k) = params.ray_plane_k
        && cloud.len() >= k
    {
        let p = RayPlaneParams {
            k,
            max_radius_m: voxel_m.map_or(f64::INFINITY, |v| RAY_PLANE_RADIUS_VOXELS * v),
            // One plane per voxel-wide patch: the voxel grid keeps no finer detail anyway.
            cell_m: voxel_m,
            ..RayPlaneParams::default()
        };
        ray_plane_filter(&mut cloud, &p).map_err(filter_err(what))?;
    }
    if let Some(voxel) = voxel_m {
        let p = VoxelDownsampleParams {
            voxel_size_m: voxel,
            anchor: VoxelAnchor::FrameOrigin,
        };
        cloud = voxel_downsample(&cloud, &p).map_err(filter_err(what))?;
    }
    if cloud.len() < MIN_VIEW_POINTS {
        return Err(few(&cloud));
    }
    if let Some((k, std_ratio)) = params.outliers {
        let tree = index(&cloud, what)?;
        let p = StatisticalOutlierParams {
            k: k.min(cloud.len() - 1),
            std_ratio,
        };
        let keep = statistical_outlier_removal(&cloud, &tree, &p).map_err(filter_err(what))?;
        cloud = cloud.select(&keep).map_err(|_| few(&cloud))?;
        if cloud.len() < MIN_VIEW_POINTS {
            return Err(few(&cloud));
        }
    }
    Ok(cloud)
}

/// The median distance from the camera of the points within the absolute depth limits (infinite
/// when there are none, so that the relative limit then cuts nothing).
fn median_range_m(cloud: &PointCloud, params: &Preprocess) -> f64 {
    let (lo, hi) = (params.min_depth_m, params.max_depth_m);
    let mut ranges: Vec<f64> = cloud
        .positions
        .iter()
        .map(|p| f64::from(p.coords.norm()))
        .filter(|&r| r >= lo && r <= hi)
        .collect();
    if ranges.is_empty() {
        return f64::INFINITY;
    }
    let mid = ranges.len() / 2;
    *ranges.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;
    use cellscan_geom::Point3f;

    #[test]
    fn a_plane_in_front_of_the_camera_gets_normals_towards_it() {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                pts.push(Point3f::new(i as f32 * 0.002, j as f32 * 0.002, 0.5));
            }
        }
        // One far point, beyond max_depth.
        pts.push(Point3f::new(0.0, 0.0, 3.0));
        let cloud = PointCloud::from_positions(pts);
        let params = Preprocess {
            max_depth_m: 1.0,
            voxel_m: Some(0.004),
            ..Preprocess::default()
        };
        let out = preprocess_view(&cloud, &params, None, "test").unwrap();
        assert!(out.len() >= 380 && out.len() <= 441, "{} points", out.len());
        assert!(out.positions.iter().all(|p| p.z < 1.0));
        let normals = out.normals.as_ref().unwrap();
        assert!(
            normals.iter().all(|n| n.z < -0.99),
            "normals face the camera at the origin"
        );
        let tiny = PointCloud::from_positions(vec![Point3f::new(0.0, 0.0, 1.0); 5]);
        assert!(matches!(
            preprocess_view(&tiny, &Preprocess::default(), None, "tiny"),
            Err(Error::TooFewPoints { .. })
        ));
    }

    /// A 40 x 40 plane at 0.5 m (2 mm spacing), and `n_far` points on a grid at `far_z`.
    fn plane_and(n_far: usize, far_z: f32) -> PointCloud {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                pts.push(Point3f::new(i as f32 * 0.002, j as f32 * 0.002, 0.5));
            }
        }
        pts.extend(
            (0..n_far)
                .map(|k| Point3f::new((k % 20) as f32 * 0.004, (k / 20) as f32 * 0.004, far_z)),
        );
        PointCloud::from_positions(pts)
    }

    #[test]
    fn points_beyond_the_relative_depth_limit_are_dropped() {
        // A background 4 times as far as the plane: dropped by the default limit, kept without it.
        let far = plane_and(200, 2.0);
        let cut = preprocess_points(&far, &Preprocess::default(), Some(0.004), "far").unwrap();
        assert!(cut.positions.iter().all(|p| p.z < 1.0));
        let off = Preprocess {
            max_depth_ratio: None,
            ..Preprocess::default()
        };
        let kept = preprocess_points(&far, &off, Some(0.004), "far").unwrap();
        assert!(kept.positions.iter().any(|p| p.z > 1.9));
        // The median is over the points within the absolute limits: 2000 points at 5 m, beyond
        // `max_depth`, would otherwise put it there, and the background at 2 m would stay.
        let mut cloud = plane_and(200, 2.0);
        cloud
            .positions
            .extend(plane_and(2000, 5.0).positions.into_iter().skip(1600));
        let limited = Preprocess {
            max_depth_m: 6.0,
            ..Preprocess::default()
        };
        let pulled = preprocess_points(&cloud, &limited, Some(0.004), "far").unwrap();
        assert!(
            pulled.positions.iter().any(|p| p.z > 1.9),
            "median pulled to 5 m"
        );
        let limited = Preprocess {
            max_depth_m: 3.0,
            ..limited
        };
        let with = preprocess_points(&cloud, &limited, Some(0.004), "far").unwrap();
        assert!(with.positions.iter().all(|p| p.z < 1.0));
        for bad in [0.5, f64::NAN] {
            let p = Preprocess {
                max_depth_ratio: Some(bad),
                ..Preprocess::default()
            };
            assert!(matches!(
                preprocess_points(&far, &p, None, "far"),
                Err(Error::InvalidParameter {
                    name: "max_depth_ratio",
                    ..
                })
            ));
        }
    }
}
