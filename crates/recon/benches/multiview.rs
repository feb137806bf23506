//! 10 simulated views of 100k points each reconstructed by cellscan, and by Open3D's multiway
//! pipeline on the same views, starts and pairs (`multiview_open3d.py`), side by side in one run.
//!
//! ```sh
//! cargo bench -p cellscan-recon --bench multiview   # needs /work/venv-peers (Open3D) for the peer row
//! ```
//!
//! `-- --no-peer` runs cellscan alone. The model is fused at 2 mm (Open3D's side does not fuse).
//!
//! Measured (2026-12-23 16:05, same run, load average 1.6, a machine on which both sides ran 1.4-1.6x
//! slower than on 12-14): cellscan 7.86 s (preprocessing 1.20 s, pairwise 5.41 s, fusion 1.26 s), worst
//! relative pose 0.057° / 0.20 mm; Open3D multiway 48.08 s, 0.52° / 4.67 mm: 6.12x. The ray-plane
//! filter leaves these views alone (thinned to 100k, they are sparser than its two 0.8 mm voxels);
//! forced on, it gave 0.047° / 0.18 mm for 0.7 s more preprocessing (10.43 s against Open3D's 49.79 s
//! in that run, 4.77x). On 2026-12-14 06:14 (load average 0.4-1.3): cellscan 5.75 s (preprocessing 0.80 s,
//! pairwise 3.94 s: 43 pairs, each view's 8 best plus a spanning forest, every pair started at cellscan
//! ICP's local bound; fusion 1.01 s; 500 ICP iterations), worst relative pose 0.057° / 0.20 mm from
//! 2.08° / 18.5 mm; Open3D multiway on the same 43 pairs 31.07 s, 0.52° / 4.67 mm: Open3D / cellscan
//! time 5.40x (the run after: 5.86 s against 33.36 s, 5.69x). With the robot priors at 1° / 5 mm
//! (05:44): 6.11 s, 0.061° / 0.28 mm against 39.22 s, 6.42x. Before the views were cropped at 3x their median range (both sides kept the floor
//! 1.3-2.4 m away): 6.56 s, 0.048° / 0.28 mm against Open3D's 39.95 s, 3.71° / 10.1 mm (6.09x); 02:17
//! the same day, 11.96 s against 43.48 s, 3.64x, 1638 iterations; 00:00, 22.9 s, 0.109° / 0.52 mm,
//! 1.74x; session 3 (all 45 pairs, finest stage to 1e-3 voxel, one refining pass): cellscan 93.5 s,
//! 0.086° / 0.41 mm; Open3D 111.6 s on the 45 pairs, 1.19x.

use cellscan_cloud::PointCloud;
use cellscan_geom::{Iso3, Vec3, worst_relative_difference};
use cellscan_io::{WriteOptions, write_cloud};
use cellscan_recon::{Preprocess, ReconParams, ViewSet, preprocess_points, reconstruct};
use cellscan_sim::{PoseNoise, ViewPlan, builtin, simulate_views};
use std::time::Instant;

const PEER_PYTHON: &str = "/work/venv-peers/bin/python";

fn matrix(p: &Iso3) -> serde_json::Value {
    let m = p.to_homogeneous();
    serde_json::json!(
        (0..4)
            .map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

/// The worst relative pose (deg, mm) of `poses` against `truth`.
fn worst(poses: &[Iso3], truth: &[Iso3]) -> (f64, f64) {
    let d = worst_relative_difference(poses, truth);
    (d.rotation_rad.to_degrees(), d.translation_m * 1e3)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sim = builtin("door_cell")?;
    sim.arm.error = PoseNoise::default();
    sim.plan = ViewPlan::Hemisphere {
        count: 10,
        radius_m: 0.35,
        min_elevation_deg: 50.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    let simulated = simulate_views(&sim, 1)?;
    let truth: Vec<Iso3> = simulated
        .views
        .iter()
        .map(|v| v.world_from_camera)
        .collect();
    // Starting poses 2° and 5 mm off (fixed directions per view), views thinned to 100k points.
    let starts: Vec<Iso3> = truth
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let a = (k as f64) * 2.4;
            let dir = Vec3::new(a.cos(), a.sin(), 0.5).normalize();
            t * Iso3::new(
                dir.cross(&Vec3::z()).normalize() * 0.005,
                dir * 2f64.to_radians(),
            )
        })
        .collect();
    // Both sides get the same views: cropped at 3x their median range (the default relative depth
    // limit, which drops the floor 1.3-2.4 m away), then thinned to 100k points; cellscan's own
    // preprocessing (the ray-plane filter among it) runs inside its timed reconstruction.
    let crop_only = Preprocess {
        voxel_m: None,
        ray_plane_k: None,
        outliers: None,
        ..Preprocess::default()
    };
    let views: Vec<PointCloud> = simulated
        .views
        .iter()
        .map(|v| {
            let cropped = preprocess_points(&v.cloud_in_camera, &crop_only, None, "view")?;
            let keep: Vec<usize> = (0..100_000).map(|i| i * cropped.len() / 100_000).collect();
            Ok(PointCloud::from_positions(
                keep.iter().map(|&i| cropped.positions[i]).collect(),
            ))
        })
        .collect::<Result<_, cellscan_recon::Error>>()?;
    let mut set = ViewSet::from_clouds(
        views
            .iter()
            .zip(&starts)
            .enumerate()
            .map(|(k, (c, s))| (format!("v{k}"), c.clone(), *s))
            .collect(),
    );
    // A voxel under the thinned spacing (~1.6 mm at 0.35 m): the views keep their 100k points.
    set.preprocess.voxel_m = Some(0.0008);
    set.preprocess.max_depth_ratio = None;
    let mut params = ReconParams::default();
    // The model at 2 mm, about the views' own spacing (the default would be the 0.8 mm above, which
    // merges nothing and only makes a million-point model). Open3D's side does not fuse at all.
    params.fusion.voxel_m = Some(0.002);
    let t = Instant::now();
    let result = reconstruct(&set, &params)?;
    let ours_s = t.elapsed().as_secs_f64();
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let ours = worst(&poses, &truth);
    println!(
        "cellscan: 10 views x 100k points in {ours_s:.2} s ({:?}); worst relative pose {:.3} deg / {:.2} mm (start {:.2} deg / {:.1} mm)",
        result.timing,
        ours.0,
        ours.1,
        worst(&starts, &truth).0,
        worst(&starts, &truth).1
    );
    let iterations: u32 = result.edges.iter().map(|e| e.iterations).sum();
    println!(
        "cellscan: {} edges ({} kept), {iterations} ICP iterations in all",
        result.edges.len(),
        result
            .edges
            .iter()
            .filter(|e| e.status == cellscan_recon::EdgeStatus::Kept)
            .count()
    );
    if std::env::args().any(|a| a == "--no-peer") {
        return Ok(());
    }
    let dir = tempfile::tempdir()?;
    for (k, c) in views.iter().enumerate() {
        write_cloud(
            &dir.path().join(format!("view_{k}.ply")),
            c,
            &WriteOptions::default(),
        )?;
    }
    let pairs: Vec<[usize; 2]> = result.edges.iter().map(|e| [e.i, e.j]).collect();
    std::fs::write(
        dir.path().join("pairs.json"),
        serde_json::to_string(&pairs)?,
    )?;
    std::fs::write(
        dir.path().join("start.json"),
        serde_json::to_string(&starts.iter().map(matrix).collect::<Vec<_>>())?,
    )?;
    std::fs::write(
        dir.path().join("truth.json"),
        serde_json::to_string(&truth.iter().map(matrix).collect::<Vec<_>>())?,
    )?;
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/multiview_open3d.py");
    match std::process::Command::new(PEER_PYTHON)
        .arg(script)
        .arg(dir.path())
        .output()
    {
        Ok(out) if out.status.success() => {
            // Open3D may print its own warnings on stdout: the answer is the last JSON line.
            let text = String::from_utf8_lossy(&out.stdout);
            let line = text
                .lines()
                .rev()
                .find(|l| l.starts_with('{'))
                .unwrap_or("");
            let peer: serde_json::Value = serde_json::from_str(line)?;
            let peer_s = peer["seconds"].as_f64().unwrap_or(f64::NAN);
            println!(
                "open3d multiway: same views and {} pairs in {peer_s:.2} s; worst relative pose {:.3} deg / {:.2} mm",
                pairs.len(),
                peer["worst_rot_deg"],
                peer["worst_trans_mm"]
            );
            println!("ratio open3d / cellscan time: {:.2}x", peer_s / ours_s);
        }
        Ok(out) => println!(
            "open3d multiway failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) => println!("open3d multiway skipped ({PEER_PYTHON}: {e})"),
    }
    Ok(())
}
