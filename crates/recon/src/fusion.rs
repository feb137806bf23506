//! Fusion: the views moved to their refined poses, merged, voxel-averaged, optionally mean-filtered,
//! cleaned of outliers, and given fresh normals oriented towards the cameras that saw each point.

use crate::Error;
use cellscan_cloud::{KdTree, PointCloud, SpatialIndex};
use cellscan_filter::{
    MeanFilterMode, MeanFilterParams, Neighborhood, NormalOrientation, NormalsParams,
    StatisticalOutlierParams, VoxelAnchor, VoxelDownsampleParams, estimate_normals, mean_filter,
    statistical_outlier_removal, voxel_downsample,
};
use cellscan_geom::Iso3;

/// Parameters of [`fuse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionParams {
    /// Voxel of the model, metres. Default `None`: the views' voxel.
    pub voxel_m: Option<f64>,
    /// Mean filter `(k, along_normal)`. Default `None` (off).
    pub mean_filter: Option<(usize, bool)>,
    /// Statistical outlier removal `(k, std_ratio)`. Default `Some((20, 2.0))`.
    pub outliers: Option<(usize, f64)>,
    /// Neighbours for the model's normals. Default 20.
    pub normals_k: usize,
}

impl Default for FusionParams {
    fn default() -> Self {
        Self {
            voxel_m: None,
            mean_filter: None,
            outliers: Some((20, 2.0)),
            normals_k: 20,
        }
    }
}

fn err(source: cellscan_filter::Error) -> Error {
    Error::Filter {
        what: "fusion".into(),
        source,
    }
}

fn too_few(points: usize) -> Error {
    Error::TooFewPoints {
        what: "fusion".into(),
        points,
        needed: crate::MIN_VIEW_POINTS,
    }
}

/// Merges `views` (camera frames) at `world_from_camera` into one model.
///
/// # Errors
/// [`Error::Filter`], or [`Error::TooFewPoints`] when too little is left.
pub fn fuse(
    views: &[PointCloud],
    world_from_camera: &[Iso3],
    params: &FusionParams,
    default_voxel_m: f64,
) -> Result<PointCloud, Error> {
    let mut merged = PointCloud::default();
    for (cloud, pose) in views.iter().zip(world_from_camera) {
        let mut seen = cloud.clone();
        seen.normals = Some(towards_camera(&cloud.positions));
        seen.transform(pose);
        merged.concatenate(&seen);
    }
    let voxel = params.voxel_m.unwrap_or(default_voxel_m);
    let p = VoxelDownsampleParams {
        voxel_size_m: voxel,
        anchor: VoxelAnchor::FrameOrigin,
    };
    let mut model = voxel_downsample(&merged, &p).map_err(err)?;
    // The averaged directions to the cameras tell each model point which side its cameras were on.
    let side = model.normals.take();
    if model.len() < crate::MIN_VIEW_POINTS {
        return Err(too_few(model.len()));
    }
    let tree = KdTree::build(&model.positions).map_err(|_| too_few(model.len()))?;
    let mut keep: Option<Vec<u32>> = None;
    if let Some((k, std_ratio)) = params.outliers {
        let p = StatisticalOutlierParams {
            k: k.min(model.len() - 1),
            std_ratio,
        };
        keep = Some(statistical_outlier_removal(&model, &tree, &p).map_err(err)?);
    }
    let (mut model, side) = match keep {
        Some(keep) => {
            let side = side.map(|s| keep.iter().map(|&k| s[k as usize]).collect::<Vec<_>>());
            (model.select(&keep).map_err(|_| too_few(0))?, side)
        }
        None => (model, side),
    };
    if model.len() < crate::MIN_VIEW_POINTS {
        return Err(too_few(model.len()));
    }
    let tree = KdTree::build(&model.positions).map_err(|_| too_few(model.len()))?;
    let normals = NormalsParams {
        neighborhood: Neighborhood::Knn {
            k: params.normals_k.min(model.len()),
        },
        orientation: NormalOrientation::Unoriented,
    };
    estimate_normals(&mut model, &tree, &normals).map_err(err)?;
    orient_like(&mut model, side.as_deref());
    if let Some((k, along_normal)) = params.mean_filter {
        let p = MeanFilterParams {
            neighborhood: Neighborhood::Knn {
                k: k.min(model.len()),
            },
            mode: if along_normal {
                MeanFilterMode::AlongNormal
            } else {
                MeanFilterMode::Full
            },
        };
        mean_filter(&mut model, &tree, &p).map_err(err)?;
    }
    Ok(model)
}

/// The unit direction from each point (camera frame) to the camera.
fn towards_camera(points: &[cellscan_geom::Point3f]) -> Vec<cellscan_geom::Vec3f> {
    points
        .iter()
        .map(|p| -p.coords.try_normalize(0.0).unwrap_or_default())
        .collect()
}

/// Flips each normal of `model` that points away from the reference side `side`.
fn orient_like(model: &mut PointCloud, side: Option<&[cellscan_geom::Vec3f]>) {
    if let (Some(normals), Some(side)) = (model.normals.as_mut(), side) {
        for (n, s) in normals.iter_mut().zip(side) {
            if n.dot(s) < 0.0 {
                *n = -*n;
            }
        }
    }
}

/// How well a view (camera frame) at `world_from_camera` fits `model`: `(fitness, rmse_m)` of its
/// points within `max_dist_m` of the model.
pub fn fit_to_model(
    view: &PointCloud,
    world_from_camera: &Iso3,
    model_index: &KdTree,
    max_dist_m: f64,
) -> (f64, f64) {
    let moved = view.transformed(world_from_camera);
    let (mut n, mut sum) = (0usize, 0.0f64);
    for p in &moved.positions {
        if let Some(nb) = model_index.nearest_within(p, max_dist_m as f32) {
            n += 1;
            sum += f64::from(nb.dist_sq);
        }
    }
    if n == 0 {
        return (0.0, f64::NAN);
    }
    (
        n as f64 / moved.len().max(1) as f64,
        (sum / n as f64).sqrt(),
    )
}
