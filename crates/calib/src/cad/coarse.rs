//! The coarse stage: a start transform (guess, picked pairs, or global registration), the scan cropped
//! to the CAD around it, and a staged point-to-plane alignment of the scan to the sampled CAD surface that takes
//! the start from tens of millimetres and degrees off to about a millimetre.

use super::error::CadError;
use super::params::CadStart;
use super::similarity::Similarity;
use cellscan_cloud::{Aabb, PointCloud};
use cellscan_filter::{VoxelDownsampleParams, voxel_downsample};
use cellscan_geom::{Point3, Point3f};
use cellscan_register::{
    AlignParams, CorrespondenceParams, DeltaCriteria, FeatureCloud, FeatureParams, GlobalParams,
    Kernel, Method, align, register_global, umeyama,
};

/// What the global start found (for the report).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalStart {
    /// Share of CAD samples with a scan point within the inlier distance.
    pub fitness: f64,
    /// Their RMS distance, metres.
    pub inlier_rmse_m: f64,
}

/// The start transform from `start`; `cad_samples` and `scan_down` are only used for [`CadStart::Global`].
pub(crate) fn start_transform(
    start: &CadStart,
    cad_samples: &PointCloud,
    scan_down: &PointCloud,
    voxel_m: f64,
    with_scale: bool,
) -> Result<(Similarity, Option<GlobalStart>), CadError> {
    match start {
        CadStart::Init(iso) => Ok((Similarity::rigid(*iso), None)),
        CadStart::Pairs(pairs) => {
            if pairs.len() < 3 {
                return Err(CadError::Start {
                    reason: format!("{} point pairs given, at least 3 are needed", pairs.len()),
                });
            }
            let (src, dst): (Vec<Point3>, Vec<Point3>) = pairs.iter().copied().unzip();
            let (iso, scale) = umeyama(&src, &dst, None, with_scale).ok_or_else(|| CadError::Start {
                reason: "the picked CAD points are collinear (or repeated): they leave a rotation free".into(),
            })?;
            Ok((Similarity { iso, scale }, None))
        }
        CadStart::Global => {
            let features = FeatureParams::from_voxel(voxel_m);
            let wrap = |stage| move |source| CadError::Register { stage, source };
            let scan_f = FeatureCloud::from_cloud(scan_down, &features)
                .map_err(wrap("global start, scan features"))?;
            let cad_f = FeatureCloud::from_cloud(cad_samples, &features)
                .map_err(wrap("global start, CAD features"))?;
            let g = register_global(&scan_f, &cad_f, &GlobalParams::from_voxel(voxel_m))
                .map_err(wrap("global start"))?;
            if g.inliers < 3 {
                return Err(CadError::Start {
                    reason: format!(
                        "global registration found no consistent match ({} of {} feature matches agree)",
                        g.inliers, g.correspondences
                    ),
                });
            }
            Ok((
                Similarity::rigid(g.target_from_source),
                Some(GlobalStart {
                    fitness: g.fitness,
                    inlier_rmse_m: g.inlier_rmse_m,
                }),
            ))
        }
    }
}

/// The scan points inside the box of the CAD moved by `scan_from_cad`, grown by `margin_m`.
pub(crate) fn crop_to_cad(
    scan: &PointCloud,
    cad_box: &Aabb,
    scan_from_cad: &Similarity,
    margin_m: f64,
) -> Vec<Point3f> {
    let (lo, hi) = (cad_box.min, cad_box.max);
    let mut min = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut max = -min;
    for k in 0..8 {
        let c = Point3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let p = scan_from_cad.apply(&c);
        min = min.inf(&p);
        max = max.sup(&p);
    }
    let (min, max) = (min.map(|v| v - margin_m), max.map(|v| v + margin_m));
    scan.positions
        .iter()
        .copied()
        .filter(|p| (0..3).all(|k| f64::from(p[k]) >= min[k] && f64::from(p[k]) <= max[k]))
        .collect()
}

/// Voxel-averages `points` at `voxel_m`.
pub(crate) fn downsample(points: Vec<Point3f>, voxel_m: f64) -> Result<PointCloud, CadError> {
    let cloud = PointCloud::from_positions(points);
    if cloud.is_empty() {
        return Ok(cloud);
    }
    voxel_downsample(
        &cloud,
        &VoxelDownsampleParams {
            voxel_size_m: voxel_m,
            ..VoxelDownsampleParams::default()
        },
    )
    .map_err(|e| CadError::Start {
        reason: format!("downsampling the scan: {e}"),
    })
}

/// Point-to-plane ICP of `scan_down` to the CAD samples (their exact face normals; scaled by the
/// estimate's scale) from `init`, in stages whose correspondence bound shrinks from `max_offset_m`
/// (the start's error it should take) to two voxels, with a Huber kernel at a third of each bound.
pub(crate) fn coarse_align(
    cad_samples: &PointCloud,
    scan_down: &PointCloud,
    init: &Similarity,
    voxel_m: f64,
    max_offset_m: f64,
    skip_down_faces: bool,
) -> Result<Similarity, CadError> {
    // Faces that point down in the scan frame (a table's underside, a box's bottom) are not seen by
    // a scanner above the cell, and a scan surface within the start error of such a face would be
    // pulled onto it: they are left out here (the corners do not need this).
    let (mut positions, mut normals) = (Vec::new(), Vec::new());
    if let Some(ns) = &cad_samples.normals {
        for (p, n) in cad_samples.positions.iter().zip(ns) {
            if skip_down_faces && init.rotate(&n.cast::<f64>()).z < -0.7 {
                continue;
            }
            positions.push(*p * init.scale as f32);
            normals.push(*n);
        }
    }
    let target = PointCloud {
        positions,
        normals: Some(normals),
        ..PointCloud::default()
    };
    let mut cad_from_scan = init.iso.inverse();
    let mut bound = max_offset_m.max(4.0 * voxel_m);
    loop {
        let params = AlignParams {
            method: Method::PointToPlane,
            kernel: Kernel::Huber { c_m: bound / 3.0 },
            correspondences: CorrespondenceParams {
                max_dist_m: bound,
                // No trimming: from tens of millimetres off, the farthest pairs are the walls that
                // hold the sliding directions (a cell scan is mostly floor and table tops).
                trim_quantile: 1.0,
                ..CorrespondenceParams::default()
            },
            stop: DeltaCriteria {
                rotation_eps_rad: 1e-6,
                translation_eps_m: 1e-2 * voxel_m,
                max_iterations: 40,
                ..DeltaCriteria::default()
            },
            ..AlignParams::default()
        };
        // A coarser scan for the wider bounds: parts smaller than the start error (table legs,
        // brackets) blur instead of locking onto their neighbours' copies.
        let stage_voxel = (bound / 4.0).max(voxel_m);
        let stage_scan = if stage_voxel > 1.01 * voxel_m {
            downsample(scan_down.positions.clone(), stage_voxel)?
        } else {
            scan_down.clone()
        };
        let r = align(&target, &stage_scan, cad_from_scan, &params).map_err(|source| {
            CadError::Register {
                stage: "coarse alignment",
                source,
            }
        })?;
        cad_from_scan = r.target_from_source;
        if bound <= 2.0 * voxel_m {
            break;
        }
        bound = (bound / 2.5).max(2.0 * voxel_m);
    }
    Ok(Similarity {
        iso: cad_from_scan.inverse(),
        scale: init.scale,
    })
}
