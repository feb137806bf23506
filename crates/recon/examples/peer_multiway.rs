//! cellscan's reconstruction on the peer benchmark's 4-view panel chain (`multiway4`), scored like the
//! Open3D multiway row of `../shared/bench/peer_bench.py`.
//!
//! ```sh
//! /work/venv-peers/bin/python ../shared/bench/peer_bench.py --mode synth --dump DIR --dump-only
//! cargo run --release -p cellscan-recon --example peer_multiway -- DIR [--no-denoise]
//! ```
//! The starting poses are the benchmark's perturbed pairwise starts chained from view 0 (about 5° and
//! 20 mm off each); there is no robot, so view 0 is fixed and no priors are used, as Open3D does.

use cellscan_geom::{Iso3, LengthUnit, pose_difference};
use cellscan_io::{ReadOptions, read_cloud, read_pose_file};
use cellscan_recon::{ReconParams, ViewSet, reconstruct};
use std::path::Path;
use std::time::Instant;

fn pose(dir: &Path, name: &str) -> Result<Iso3, Box<dyn std::error::Error>> {
    Ok(read_pose_file(&dir.join(name))?.in_metres(LengthUnit::Millimetre))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: peer_multiway DUMP_DIR")?;
    let dir = Path::new(&dir);
    let opts = ReadOptions {
        unit: Some(LengthUnit::Millimetre),
        ..ReadOptions::default()
    };
    let init = |j: usize, i: usize| pose(dir, &format!("init_multiway_view{j}_to_view{i}.json"));
    let n1 = init(1, 0)?;
    let starts = [Iso3::identity(), n1, init(2, 0)?, n1 * init(3, 1)?];
    let mut views = Vec::new();
    let mut truth = Vec::new();
    for (k, start) in starts.iter().enumerate() {
        let cloud = read_cloud(&dir.join(format!("multiway_view{k}.ply")), &opts)?;
        views.push((format!("view{k}"), cloud, *start));
        truth.push(pose(dir, &format!("gt_multiway_world_from_view{k}.json"))?);
    }
    let centroids: Vec<_> = views
        .iter()
        .map(|(_, c, _)| {
            let s = c
                .positions
                .iter()
                .fold(nalgebra::Vector3::<f64>::zeros(), |s, p| {
                    s + p.coords.cast::<f64>()
                });
            nalgebra::Point3::from(s / c.len() as f64)
        })
        .collect();
    let set = ViewSet::from_clouds(views);
    let mut params = ReconParams {
        voxel_m: 0.001,
        prior_sigma: None,
        anchor: Some(0),
        ..ReconParams::default()
    };
    params.pairs.overlap_dist_m = 0.05;
    if std::env::args().any(|a| a == "--no-denoise") {
        // The finest stage on the views as they are (the default before `denoised_cellscan`).
        params.pairs.align.cellscan.denoise_min_noise = None;
        params.pairs.align.cellscan.prepare.denoise_finest = false;
    }
    let t = Instant::now();
    let result = reconstruct(&set, &params)?;
    let seconds = t.elapsed().as_secs_f64();
    let (mut worst_rot, mut worst_trans, mut worst_centroid) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..4 {
        let est = result.views[k].world_from_camera;
        let d = pose_difference(&est, &truth[k]);
        let centroid_mm = ((est * centroids[k]) - (truth[k] * centroids[k])).norm() * 1e3;
        let s = pose_difference(&starts[k], &truth[k]);
        println!(
            "view{k}: start {:.4} deg / {:.3} mm -> {:.4} deg / {:.3} mm (centroid {:.3} mm)",
            s.rotation_rad.to_degrees(),
            s.translation_m * 1e3,
            d.rotation_rad.to_degrees(),
            d.translation_m * 1e3,
            centroid_mm
        );
        worst_rot = worst_rot.max(d.rotation_rad.to_degrees());
        worst_trans = worst_trans.max(d.translation_m * 1e3);
        worst_centroid = worst_centroid.max(centroid_mm);
    }
    for e in &result.edges {
        println!(
            "edge {}-{}: fitness {:.3} rmse {:.3} mm {:?}",
            e.i,
            e.j,
            e.fitness,
            e.rmse_m * 1e3,
            e.status
        );
    }
    println!(
        "cellscan multiway4: max {worst_rot:.4} deg / {worst_trans:.3} mm (centroid {worst_centroid:.3} mm) in {seconds:.2} s \
         (Open3D in ../shared/bench/README.md: max 1.4339 deg / 9.007 mm, centroid 6.644 mm); timing {:?}",
        result.timing
    );
    Ok(())
}
