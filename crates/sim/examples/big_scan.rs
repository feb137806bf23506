//! Writes a big laser scan of a simulated cell for the bounded-memory measurements (issue 11): a
//! binary little-endian PLY of exactly N points (x, y, z, intensity as floats: 16 bytes a point), the
//! cell's CAD beside it, displaced by a known `scan_from_cad`, and that transform.
//!
//! `cargo run --release -p cellscan-sim --example big_scan -- /tmp/big.ply 50000000` writes
//! `/tmp/big.ply` (800 MB), `/tmp/big_cad.stl` (metres) and `/tmp/big_truth.json`. The cell is a
//! table with three boxes and an L-bracket in a room (floor and two walls, in the scan but not in the
//! CAD), scanned from stations around it at the angular step that gives about N points, 0.5 mm range
//! noise. The points are written station by station, so the file never has to fit in memory twice.
//!
//! The measurements it serves (`/usr/bin/time -v` prints "Maximum resident set size"):
//! ```text
//! /usr/bin/time -v cellscan filter /tmp/big.ply --voxel 5mm -o /tmp/big_5mm.ply
//! /usr/bin/time -v cellscan calibrate --cad /tmp/big_cad.stl --cad-unit m --scan /tmp/big.ply -o /tmp/big_calib.json
//! ```
//!
//! Measured 2026-12-13 on the 2-core, 24 GB dev machine at load average 12-14 (other helpers'
//! builds), 50M points: writing the scan 77 s (0.9 GB peak); `filter --voxel 5mm` (50M -> 5.79M
//! points) 1.81 GB peak / 21.0 s reading the file whole, 1.01 GB / 21.9 s streamed (the same output
//! bytes); `filter --voxel-o3d 5mm` streamed 0.90 GB / 21.0 s; `calibrate` 1.57 GB reading the scan
//! whole, 0.69 GB reading its positions in chunks.

use cellscan_geom::{Iso3, Quat, Vec3};
use cellscan_sim::{LaserScanner, RayScene, Role, Scene, SceneObject, Shape};
use nalgebra::Translation3;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn object(name: &str, shape: Shape, xyz: [f64; 3], yaw_deg: f64) -> Result<SceneObject> {
    let pose = Iso3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        Quat::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
    );
    Ok(SceneObject::new(name, Role::Fixture, &shape, pose)?)
}

/// The cell of the CAD calibration tests: a table, three boxes and an L-bracket (z up, metres).
fn cell() -> Result<Scene> {
    let b = |size: [f64; 3]| Shape::Box { size };
    Ok(Scene {
        name: "big_scan_cell".into(),
        objects: vec![
            object("table", b([1.2, 0.9, 0.05]), [-0.6, -0.45, -0.05], 0.0)?,
            object("box_a", b([0.25, 0.2, 0.18]), [-0.35, -0.2, 0.0], 12.0)?,
            object("box_b", b([0.15, 0.3, 0.12]), [0.15, -0.3, 0.0], -25.0)?,
            object("box_c", b([0.2, 0.2, 0.25]), [0.05, 0.12, 0.0], 40.0)?,
            object(
                "bracket",
                Shape::LBracket {
                    length: 0.22,
                    height: 0.16,
                    thickness: 0.03,
                    width: 0.12,
                },
                [-0.45, 0.1, 0.0],
                -10.0,
            )?,
        ],
    })
}

/// `scan_from_cad`: 50 mm and 4 degrees off, as in the calibration bench.
fn scan_from_cad() -> Iso3 {
    Iso3::from_parts(
        Translation3::new(0.03, -0.025, 0.03),
        Quat::from_scaled_axis(Vec3::new(0.3, -0.5, 0.81).normalize() * 4f64.to_radians()),
    )
}

fn header(n: u64) -> String {
    format!(
        "ply\nformat binary_little_endian 1.0\ncomment cellscan-sim big_scan\nelement vertex {n}\n\
         property float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n"
    )
}

fn run(out: &Path, n: u64) -> Result<()> {
    let cell = cell()?;
    let mut seen = cell.clone();
    for (name, size, xyz) in [
        ("floor", [8.0, 8.0, 0.05], [-4.0, -4.0, -0.9]),
        ("wall_x", [0.1, 8.0, 3.0], [3.0, -4.0, -0.9]),
        ("wall_y", [8.0, 0.1, 3.0], [-4.0, 2.5, -0.9]),
    ] {
        seen.objects
            .push(object(name, Shape::Box { size }, xyz, 0.0)?);
    }
    let rays = RayScene::new(&seen);
    let stations = [
        [1.3, -1.1, 0.9],
        [-1.2, -1.0, 1.1],
        [0.2, 1.3, 1.0],
        [1.1, 0.9, 1.2],
    ];
    // About 85% of the rays below the horizon hit within range: pick the step for two stations,
    // and take more stations (then the same ones again with other seeds) until N points are out.
    let per_station = n as f64 / (2.0 * 0.85);
    let step = (360.0 * 60.0 / per_station.max(1.0))
        .sqrt()
        .clamp(0.005, 5.0);
    let scanner = LaserScanner {
        azimuth_step_deg: step,
        elevation_step_deg: step,
        min_elevation_deg: -60.0,
        max_elevation_deg: 0.0,
        min_range_m: 0.3,
        max_range_m: 6.0,
        noise_m: 0.0005,
    };
    let tmp = out.with_extension("ply.part");
    let mut w = BufWriter::with_capacity(1 << 22, std::fs::File::create(&tmp)?);
    w.write_all(header(n).as_bytes())?;
    let mut written = 0u64;
    for pass in 0..16u64 {
        let s = stations[pass as usize % stations.len()];
        let world_from_scanner = Iso3::translation(s[0], s[1], s[2]);
        let scan = scanner.scan(&rays, &world_from_scanner, 7 + pass);
        let intensities = scan.intensities.unwrap_or_default();
        for (p, i) in scan.positions.iter().zip(&intensities) {
            if written == n {
                break;
            }
            let q = world_from_scanner * p.cast::<f64>();
            for v in [q.x as f32, q.y as f32, q.z as f32, *i] {
                w.write_all(&v.to_le_bytes())?;
            }
            written += 1;
        }
        eprintln!(
            "station {pass} at {s:?}: {} points, {written} of {n} written (step {step:.4} deg)",
            scan.positions.len()
        );
        if written == n {
            break;
        }
    }
    if written < n {
        return Err(format!("the stations gave only {written} of {n} points").into());
    }
    w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&tmp, out)?;
    let stem = out.with_extension("");
    let name = |suffix: &str| PathBuf::from(format!("{}{suffix}", stem.display()));
    let truth = scan_from_cad();
    let mut cad = cell.mesh_in_world();
    cad.transform(&truth.inverse());
    let cad_path = name("_cad.stl");
    cellscan_io::write_mesh(&cad_path, &cad, &cellscan_io::WriteOptions::default())?;
    let truth_path = name("_truth.json");
    let m = truth.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect();
    let json = serde_json::json!({ "scan_from_cad": { "matrix": rows, "unit": "m" }, "points": n });
    std::fs::write(&truth_path, serde_json::to_string_pretty(&json)? + "\n")?;
    eprintln!(
        "wrote {} ({n} points), {} and {}",
        out.display(),
        cad_path.display(),
        truth_path.display()
    );
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(out), Some(n)) = (
        args.first(),
        args.get(1).and_then(|s| s.parse::<u64>().ok()),
    ) else {
        eprintln!("usage: big_scan OUT.ply N");
        std::process::exit(2);
    };
    if let Err(e) = run(Path::new(out), n) {
        eprintln!("big_scan: {e}");
        std::process::exit(1);
    }
}
