//! The peer benchmark's 4-view panel chain (`multiway4` of `../shared/bench/peer_bench.py`): the
//! worst view at least 5x closer to the truth than Open3D's multiway registration on the same input.
//!
//! Uses ../shared/bench (the generator and its README, where Open3D's figures on this chain are
//! recorded) and the peers' Python venv (`CELLSCAN_PEER_PYTHON`, default `/work/venv-peers/bin/python`,
//! see ../shared/bench/README.md) to write the chain with `--dump`; skipped when either is absent.
//! The generator is seeded, so the dump is the input Open3D was measured on. Scored like the
//! benchmark's Open3D row: each view's pose against the truth, view 0 fixed, no robot priors.

use cellscan_geom::{Iso3, LengthUnit, pose_difference};
use cellscan_io::{ReadOptions, read_cloud, read_pose_file};
use cellscan_recon::{ReconParams, ViewSet, reconstruct};
use std::path::{Path, PathBuf};

fn bench_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/bench")
}

/// Open3D's worst view on the chain from the bench README's `synth_panel:multiway4` table (the
/// 2-thread row): (degrees, mm).
fn open3d_worst(readme: &str) -> Option<(f64, f64)> {
    let section = &readme[readme.find("### synth_panel:multiway4")?..];
    let row = section.lines().find(|l| l.starts_with("| 2 |"))?;
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    Some((cells.get(4)?.parse().ok()?, cells.get(5)?.parse().ok()?))
}

fn pose(dir: &Path, name: &str) -> Iso3 {
    read_pose_file(&dir.join(name))
        .unwrap()
        .in_metres(LengthUnit::Millimetre)
}

#[test]
fn the_panel_chain_ends_5x_closer_than_open3d_multiway() {
    let python = std::env::var("CELLSCAN_PEER_PYTHON")
        .unwrap_or_else(|_| "/work/venv-peers/bin/python".into());
    let (script, readme) = (
        bench_dir().join("peer_bench.py"),
        bench_dir().join("README.md"),
    );
    let Ok(readme) = std::fs::read_to_string(&readme) else {
        println!("skipped: {} is absent", readme.display());
        return;
    };
    if !script.exists() || !Path::new(&python).exists() {
        println!(
            "skipped: {} or the peers' python {python} is absent",
            script.display()
        );
        return;
    }
    let (o3d_rot, o3d_mm) = open3d_worst(&readme).expect("Open3D's multiway4 row in the README");
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(&python)
        .arg(&script)
        .args(["--mode", "synth", "--dump-only", "--dump"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "peer_bench.py --dump: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = dir.path();
    let opts = ReadOptions {
        unit: Some(LengthUnit::Millimetre),
        ..ReadOptions::default()
    };
    // The benchmark's perturbed pairwise starts (5° / 20 mm each), chained from view 0.
    let init = |j: usize, i: usize| pose(dir, &format!("init_multiway_view{j}_to_view{i}.json"));
    let n1 = init(1, 0);
    let starts = [Iso3::identity(), n1, init(2, 0), n1 * init(3, 1)];
    let views = starts
        .iter()
        .enumerate()
        .map(|(k, start)| {
            let file = dir.join(format!("multiway_view{k}.ply"));
            (
                format!("view{k}"),
                read_cloud(&file, &opts).unwrap(),
                *start,
            )
        })
        .collect();
    let truth: Vec<Iso3> = (0..4)
        .map(|k| pose(dir, &format!("gt_multiway_world_from_view{k}.json")))
        .collect();
    let mut params = ReconParams {
        voxel_m: 0.001,
        prior_sigma: None,
        anchor: Some(0),
        ..ReconParams::default()
    };
    params.pairs.overlap_dist_m = 0.05;
    let mut set = ViewSet::from_clouds(views);
    // These views are not depth images: area-uniform samples with isotropic noise, in frames with
    // no sensor at the origin, so the ray-plane filter's rays mean nothing here (with it: 0.0708° /
    // 0.413 mm, still 20x closer than Open3D).
    set.preprocess.ray_plane_k = None;
    let result = reconstruct(&set, &params).unwrap();
    let (mut rot, mut mm) = (0.0f64, 0.0f64);
    for (k, view) in result.views.iter().enumerate() {
        let d = pose_difference(&view.world_from_camera, &truth[k]);
        rot = rot.max(d.rotation_rad.to_degrees());
        mm = mm.max(d.translation_m * 1e3);
    }
    eprintln!(
        "panel chain: worst view {rot:.4} deg / {mm:.3} mm; Open3D multiway {o3d_rot} deg / {o3d_mm} mm"
    );
    // Measured: 0.032° / 0.40 mm against Open3D's 1.43° / 9.0 mm (45x / 22x). The issue asks 5x;
    // the dump is seeded, so a bound near the measurement guards against a regression too.
    assert!(
        rot * 5.0 <= o3d_rot && mm * 5.0 <= o3d_mm,
        "{rot} deg, {mm} mm"
    );
    assert!(rot < 0.06 && mm < 0.8, "{rot} deg, {mm} mm");
}
