//! The 5 Redwood living-room RGB-D frames of `../shared/data/open3d` (ICL-NUIM renders with
//! simulated Kinect noise, ground-truth trajectory) reconstructed from starts 1° and 5 mm off the
//! truth: the worst relative pose against the trajectory, with recon's default, with
//! `--no-denoise` (the finest stage on the views as they are) and with `--no-ray-plane` (no
//! ray-plane filter before the voxel grid).
//!
//! Measured (2026-12-23), the ray-plane filter on and off: 0.0711° / 4.66 mm against 0.156° /
//! 6.86 mm at 10 mm voxels, 0.0487° / 2.66 mm against 0.164° / 5.60 mm at 5 mm, and the pairwise
//! stage twice as fast on the cleaner views (1.4 s against 3.0 s, 4.5 s against 8.1 s): these
//! renders' simulated Kinect noise is along the rays too.
//!
//! Before (2026-12-14): the same poses either way at 10 mm and 5 mm voxels (0.165° / 7.7 mm and
//! 0.150° / 5.3 mm worst relative pose from 1.77° / 10 mm): the denoised stage's gate (noise above
//! 0.1 voxel and noise, not curvature, on both views) leaves these room-scale views alone; the
//! analysis it runs per view costs 15-20 % of the pairwise stage here.
//!
//! ```sh
//! cargo run --release -p cellscan-recon --example redwood_views -- [--no-denoise] [--no-ray-plane] [VOXEL_M]
//! ```

use cellscan_geom::{Iso3, Vec3, worst_relative_difference};
use cellscan_io::{DepthToCloudParams, depth_to_cloud, read_depth_image, read_intrinsics};
use cellscan_recon::{ReconParams, ViewSet, reconstruct};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/open3d/RGBD_redwood_livingroom1");
    if !dir.is_dir() {
        println!("skipped: {} is absent", dir.display());
        return Ok(());
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let no_denoise = args.iter().any(|a| a == "--no-denoise");
    let no_ray_plane = args.iter().any(|a| a == "--no-ray-plane");
    let voxel: f64 = args.iter().find_map(|a| a.parse().ok()).unwrap_or(0.01);
    let intrinsics = read_intrinsics(&dir.join("camera_primesense.json"))?;
    let truth = cellscan_io::read_trajectory_log(&dir.join("trajectory.log"))?;
    let params = DepthToCloudParams {
        max_depth_m: 4.0,
        ..DepthToCloudParams::default()
    };
    let mut views = Vec::new();
    for (k, t) in truth.iter().enumerate() {
        let depth = read_depth_image(&dir.join(format!("depth/{k:05}.png")))?;
        let cloud = depth_to_cloud(&depth, &intrinsics, None, &params)?;
        // 1° about and 5 mm along a direction of its own per view.
        let a = k as f64 * 2.4;
        let dir = Vec3::new(a.cos(), a.sin(), 0.5).normalize();
        let start = t * Iso3::new(
            dir.cross(&Vec3::z()).normalize() * 0.005,
            dir * 1f64.to_radians(),
        );
        views.push((format!("frame{k}"), cloud, start));
    }
    let starts: Vec<Iso3> = views.iter().map(|v| v.2).collect();
    let mut set = ViewSet::from_clouds(views);
    if no_ray_plane {
        set.preprocess.ray_plane_k = None;
    }
    let mut p = ReconParams {
        voxel_m: voxel,
        ..ReconParams::default()
    };
    if no_denoise {
        p.pairs.align.cellscan.denoise_min_noise = None;
        p.pairs.align.cellscan.prepare.denoise_finest = false;
    }
    let result = reconstruct(&set, &p)?;
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let worst = |poses: &[Iso3]| {
        let d = worst_relative_difference(poses, &truth);
        (d.rotation_rad.to_degrees(), d.translation_m * 1e3)
    };
    let (s, r) = (worst(&starts), worst(&poses));
    println!(
        "redwood 5 frames, voxel {:.1} mm{}{}: worst relative pose {:.3} deg / {:.2} mm -> {:.4} deg / {:.3} mm ({} edges, {:.1} s pairwise)",
        voxel * 1e3,
        if no_denoise { ", no denoise" } else { "" },
        if no_ray_plane { ", no ray-plane" } else { "" },
        s.0,
        s.1,
        r.0,
        r.1,
        result.edges.len(),
        result.timing.pairwise_s
    );
    Ok(())
}
