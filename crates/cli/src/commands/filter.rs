//! `cellscan filter`: the preprocessing steps, applied in the order given.

use crate::args::FilterArgs;
use crate::filter_steps::{Neighbors, Step, parse_steps};
use crate::output::print_json;
use crate::{bad_input, config, scan_read};
use anyhow::{Context, Result};
use cellscan_cloud::{Aabb, KdTree, PointCloud};
use cellscan_filter as f;
use cellscan_geom::Point3;
use serde::Serialize;
use std::time::Instant;

/// What one step did.
#[derive(Debug, Serialize)]
struct StepReport {
    step: String,
    points_in: usize,
    points_out: usize,
    ms: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    note: Option<String>,
}

pub fn run(args: &FilterArgs) -> Result<()> {
    let steps = parse_steps(&args.steps)?;
    if steps.is_empty() {
        bad_input!("no steps given; see `cellscan filter --help`");
    }
    let opts = config::read_options(&args.input_opts)?;
    let mut reports = Vec::with_capacity(steps.len());
    // A first voxel step streams the file (a chunk at a time), so a big scan is never whole in memory.
    let (mut cloud, mut first) = match steps.first() {
        Some((label, Step::Voxel(size, o3d))) if !args.in_memory => {
            let started = Instant::now();
            let (cloud, read) = stream_voxel(args, &opts, *size, *o3d)
                .with_context(|| format!("step 1 ({label})"))?;
            let mut note = String::from(if read.streamed {
                "streamed while reading"
            } else {
                "read whole, then voxelised"
            });
            if read.invalid > 0 {
                note += &format!("; {} points with NaN/inf coordinates dropped", read.invalid);
            }
            let report = StepReport {
                step: label.clone(),
                points_in: read.points as usize,
                points_out: cloud.len(),
                ms: started.elapsed().as_secs_f64() * 1e3,
                note: Some(note),
            };
            (cloud, Some(report))
        }
        _ => (cellscan_io::read_cloud(&args.input, &opts)?, None),
    };
    for (i, (label, step)) in steps.iter().enumerate() {
        let report = match (i, first.take()) {
            (0, Some(report)) => report,
            _ => {
                let points_in = cloud.len();
                let started = Instant::now();
                let note =
                    apply(&mut cloud, step).with_context(|| format!("step {} ({label})", i + 1))?;
                StepReport {
                    step: label.clone(),
                    points_in,
                    points_out: cloud.len(),
                    ms: started.elapsed().as_secs_f64() * 1e3,
                    note,
                }
            }
        };
        if cloud.is_empty() {
            bad_input!(
                "step {} ({}) left no points; nothing was written",
                i + 1,
                report.step
            );
        }
        if !args.json && !args.quiet {
            crate::say!(
                "{:<40} {:>9} -> {:>9} points  {:>8.1} ms{}",
                report.step,
                report.points_in,
                report.points_out,
                report.ms,
                report
                    .note
                    .as_deref()
                    .map(|n| format!("  ({n})"))
                    .unwrap_or_default()
            )?;
        }
        reports.push(report);
    }
    cellscan_io::write_cloud(&args.output, &cloud, &cellscan_io::WriteOptions::default())?;
    if args.json {
        return print_json(&serde_json::json!({
            "input": args.input.display().to_string(),
            "output": args.output.display().to_string(),
            "steps": reports,
        }));
    }
    if !args.quiet {
        crate::say!("wrote {} ({} points)", args.output.display(), cloud.len())?;
    }
    Ok(())
}

fn voxel_params(size: f64, o3d: bool) -> f::VoxelDownsampleParams {
    f::VoxelDownsampleParams {
        voxel_size_m: size,
        anchor: if o3d {
            f::VoxelAnchor::MinBound
        } else {
            f::VoxelAnchor::FrameOrigin
        },
    }
}

/// Voxel-downsamples the input while reading it chunk by chunk (the same cloud as reading it whole
/// and running the voxel step); Open3D anchoring reads the file twice (its minimum bound first).
/// Returns the cloud and what the read went through.
fn stream_voxel(
    args: &FilterArgs,
    opts: &cellscan_io::ReadOptions,
    size: f64,
    o3d: bool,
) -> Result<(PointCloud, scan_read::ChunkedRead)> {
    let quiet = args.quiet || args.json;
    let min = if o3d {
        let mut lo = [f32::INFINITY; 3];
        scan_read::for_each_chunk(&args.input, opts, quiet, "bounds", |c, _| {
            for p in &c.positions {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                }
            }
            Ok(())
        })?;
        Some(Point3::new(lo[0].into(), lo[1].into(), lo[2].into()))
    } else {
        None
    };
    let mut stream = f::VoxelStream::new(&voxel_params(size, o3d), min)?;
    let read = scan_read::for_each_chunk(&args.input, opts, quiet, "voxel", |c, _| {
        stream.add(&c)?;
        Ok(())
    })?;
    Ok((stream.finish()?, read))
}

fn neighborhood(n: Neighbors) -> f::Neighborhood {
    match n {
        Neighbors::Knn(k) => f::Neighborhood::Knn { k },
        Neighbors::Radius(r) => f::Neighborhood::Radius { radius_m: r as f32 },
        Neighbors::Hybrid(r, max_nn) => f::Neighborhood::Hybrid {
            radius_m: r as f32,
            max_nn,
        },
    }
}

fn keep(cloud: &mut PointCloud, indices: &[u32]) -> Result<()> {
    *cloud = cloud.select(indices)?;
    Ok(())
}

/// Runs one step on `cloud`, returning a short note on what it found.
fn apply(cloud: &mut PointCloud, step: &Step) -> Result<Option<String>> {
    let index = || KdTree::build(&cloud.positions);
    match *step {
        Step::CropBox(b) => {
            let aabb = Aabb {
                min: Point3::new(b[0], b[1], b[2]),
                max: Point3::new(b[3], b[4], b[5]),
            };
            let kept = f::crop_box(cloud, &aabb)?;
            keep(cloud, &kept)?;
        }
        Step::CropRange(min, max) => {
            let kept = f::crop_range(
                cloud,
                &f::RangeCropParams {
                    sensor_in_cloud: Point3::origin(),
                    min_range_m: min,
                    max_range_m: max,
                },
            )?;
            keep(cloud, &kept)?;
        }
        Step::RemovePlane(dist) => {
            let seg = f::segment_plane(
                cloud,
                &f::PlaneSegmentationParams {
                    distance_threshold_m: dist,
                    ..f::PlaneSegmentationParams::default()
                },
            )?;
            let rest = f::complement(&seg.inliers, cloud.len());
            let n = seg.plane.normal;
            keep(cloud, &rest)?;
            return Ok(Some(format!(
                "plane n = ({:.4}, {:.4}, {:.4}), d = {:.4} m, {} inliers",
                n.x,
                n.y,
                n.z,
                seg.plane.d,
                seg.inliers.len()
            )));
        }
        Step::LargestCluster(tolerance) => {
            let tree = index()?;
            let clusters = f::euclidean_clusters(
                cloud,
                &tree,
                &f::ClusterParams {
                    tolerance_m: tolerance as f32,
                    ..f::ClusterParams::default()
                },
            )?;
            let found = clusters.len();
            let largest = clusters.into_iter().next().unwrap_or_default();
            keep(cloud, &largest)?;
            return Ok(Some(format!("largest of {found} clusters")));
        }
        Step::Voxel(size, o3d) => {
            *cloud = f::voxel_downsample(cloud, &voxel_params(size, o3d))?;
        }
        Step::Uniform(every_k) => {
            let kept = f::uniform_downsample(cloud, &f::UniformDownsampleParams { every_k })?;
            keep(cloud, &kept)?;
        }
        Step::Random(fraction, seed) => {
            let kept = f::random_downsample(cloud, &f::RandomDownsampleParams { fraction, seed })?;
            keep(cloud, &kept)?;
        }
        Step::Mean(n, along_normal) => {
            let tree = index()?;
            let mode = if along_normal {
                f::MeanFilterMode::AlongNormal
            } else {
                f::MeanFilterMode::Full
            };
            f::mean_filter(
                cloud,
                &tree,
                &f::MeanFilterParams {
                    neighborhood: neighborhood(n),
                    mode,
                },
            )?;
        }
        Step::RayPlane(k, radius) => {
            let report = f::ray_plane_filter(
                cloud,
                &f::RayPlaneParams {
                    k,
                    max_radius_m: radius.unwrap_or(f64::INFINITY),
                    // One plane per patch half the support wide (reconstruct's voxel and 2 voxels).
                    cell_m: radius.map(|r| r / 2.0),
                    ..f::RayPlaneParams::default()
                },
            )?;
            if report.skipped_sparse {
                return Ok(Some(format!(
                    "skipped: most points have fewer than 5 neighbours within {:.1} mm",
                    radius.unwrap_or(f64::INFINITY) * 1e3
                )));
            }
            return Ok(Some(format!(
                "{} points moved along their rays (median {:.3} mm), {} left",
                report.moved,
                report.median_move_m * 1e3,
                report.kept
            )));
        }
        Step::Sor(k, std_ratio) => {
            let tree = index()?;
            let kept = f::statistical_outlier_removal(
                cloud,
                &tree,
                &f::StatisticalOutlierParams { k, std_ratio },
            )?;
            keep(cloud, &kept)?;
        }
        Step::Ror(radius, min_neighbors) => {
            let tree = index()?;
            let kept = f::radius_outlier_removal(
                cloud,
                &tree,
                &f::RadiusOutlierParams {
                    radius_m: radius as f32,
                    min_neighbors,
                },
            )?;
            keep(cloud, &kept)?;
        }
        Step::Normals(n) => {
            let tree = index()?;
            let report = f::estimate_normals(
                cloud,
                &tree,
                &f::NormalsParams {
                    neighborhood: neighborhood(n),
                    ..f::NormalsParams::default()
                },
            )?;
            if report.flagged() > 0 {
                return Ok(Some(format!(
                    "{} degenerate, {} collinear neighbourhoods",
                    report.degenerate.len(),
                    report.collinear.len()
                )));
            }
        }
        Step::Covariances(k) => {
            let tree = index()?;
            f::estimate_covariances(
                cloud,
                &tree,
                &f::CovariancesParams {
                    neighborhood: f::Neighborhood::Knn { k },
                    ..f::CovariancesParams::default()
                },
            )?;
        }
    }
    Ok(None)
}
