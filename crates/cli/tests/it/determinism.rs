//! Every verb gives the same bytes for the same input at 1 and at 2 threads (`RAYON_NUM_THREADS`):
//! each test runs its verb once per thread count, into the same paths, and compares every file it
//! wrote and its `--json` output.
//!
//! Left out of the comparison, because they are wall times: the `ms` of each `filter --json`
//! step, and `seconds` and `mb_per_s` of `bag extract --json`. No output file holds a wall time.
//! The inputs (a small simulated cell, its job, a bag) are built once and shared by the tests.

use crate::interrupt::{outputs, small_job, snapshot};
use crate::util::stderr;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The JSON keys that are wall times.
const TIMES: [&str; 3] = ["ms", "seconds", "mb_per_s"];

/// The shared inputs: `sim/` (the small cell), `job.toml`, `panel.ply`, in the test target's
/// scratch folder.
pub fn fixture() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("determinism");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        small_job(&dir);
        let panel = dir.join("panel.ply");
        let out = threads(
            1,
            &[
                "simulate",
                "panel",
                "--points",
                "20000",
                "-o",
                panel.to_str().unwrap(),
            ],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        dir
    })
}

/// A copy of the fixture's job writing into `<fixture>/<name>_out`; returns the job file.
pub fn job_copy(name: &str) -> PathBuf {
    let job = fixture().join(format!("{name}.toml"));
    let text = std::fs::read_to_string(fixture().join("job.toml")).unwrap();
    let text = text.replace("output = \"out\"", &format!("output = \"{name}_out\""));
    std::fs::write(&job, text).unwrap();
    job
}

/// A file of the fixture, as an argument.
fn at(rel: &str) -> String {
    fixture().join(rel).to_string_lossy().into_owned()
}

/// The cloud of the fixture's view `i` (from its view set).
fn view(i: usize) -> String {
    let set: Value =
        serde_json::from_slice(&std::fs::read(fixture().join("sim/viewset.json")).unwrap())
            .unwrap();
    at(&format!(
        "sim/{}",
        set["views"][i]["cloud"].as_str().unwrap()
    ))
}

/// Runs `cellscan args` on `n` threads.
fn threads(n: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cellscan"))
        .args(args)
        .env("RAYON_NUM_THREADS", n.to_string())
        .output()
        .expect("the cellscan binary runs")
}

/// Drops the wall-time keys, everywhere in `v`.
fn without_times(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !TIMES.contains(&k.as_str()));
            m.values_mut().for_each(without_times);
        }
        Value::Array(a) => a.iter_mut().for_each(without_times),
        _ => {}
    }
}

/// What one run made: its files (by path) and its stdout (parsed and without times when JSON).
type Made = (BTreeMap<PathBuf, Vec<u8>>, Vec<u8>);

fn run_once(n: usize, args: &[&str], written: &[PathBuf]) -> Made {
    for p in written {
        if p.is_dir() {
            std::fs::remove_dir_all(p).unwrap();
        } else if p.exists() {
            std::fs::remove_file(p).unwrap();
        }
    }
    let out = threads(n, args);
    assert!(
        out.status.success(),
        "{args:?} on {n} threads: {}",
        stderr(&out)
    );
    let mut files = BTreeMap::new();
    for p in written {
        if p.is_dir() {
            for (rel, bytes) in outputs(&snapshot(p)) {
                files.insert(p.join(rel), bytes);
            }
        } else {
            let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            files.insert(p.clone(), bytes);
        }
    }
    let stdout = match serde_json::from_slice::<Value>(&out.stdout) {
        Ok(mut v) => {
            without_times(&mut v);
            v.to_string().into_bytes()
        }
        Err(_) => out.stdout,
    };
    (files, stdout)
}

/// Runs `args` at 1 and at 2 threads, asserting the same files (`written`: files and folders,
/// removed before each run) and the same stdout.
fn same_at_1_and_2_threads(args: &[&str], written: &[PathBuf]) {
    let (files1, out1) = run_once(1, args, written);
    let (files2, out2) = run_once(2, args, written);
    assert!(
        !files1.is_empty() || !out1.is_empty(),
        "{args:?} made nothing"
    );
    let names = |m: &BTreeMap<PathBuf, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&files1), names(&files2), "{args:?}");
    for (path, bytes) in &files1 {
        assert!(
            files2[path] == *bytes,
            "{args:?}: {} differs between 1 and 2 threads",
            path.display()
        );
    }
    assert!(
        out1 == out2,
        "{args:?}: stdout differs between 1 and 2 threads:\n{}\n{}",
        String::from_utf8_lossy(&out1),
        String::from_utf8_lossy(&out2)
    );
}

/// A scratch path for one test's outputs.
fn scratch(test: &str) -> PathBuf {
    let dir = fixture().join("scratch").join(test);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn info_is_deterministic() {
    same_at_1_and_2_threads(&["info", &view(0), "--json"], &[]);
}

#[test]
fn convert_is_deterministic() {
    let d = scratch("convert");
    let (pcd, ply) = (d.join("v.pcd"), d.join("v.ply"));
    same_at_1_and_2_threads(
        &["convert", &view(0), s(&pcd), "--compressed", "--json"],
        std::slice::from_ref(&pcd),
    );
    same_at_1_and_2_threads(
        &["convert", s(&pcd), s(&ply), "--unit-out", "mm"],
        std::slice::from_ref(&ply),
    );
}

#[test]
fn depth2cloud_is_deterministic() {
    let d = scratch("depth2cloud");
    let out = d.join("d.ply");
    let depth = std::fs::read_dir(fixture().join("sim/depth"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .min()
        .unwrap();
    same_at_1_and_2_threads(
        &[
            "depth2cloud",
            "--depth",
            s(&depth),
            "--intrinsics",
            &at("sim/depth/intrinsics.json"),
            "-o",
            s(&out),
            "--json",
        ],
        std::slice::from_ref(&out),
    );
}

#[test]
fn filter_is_deterministic() {
    let d = scratch("filter");
    let out = d.join("f.ply");
    same_at_1_and_2_threads(
        &[
            "filter",
            &at("panel.ply"),
            "-o",
            s(&out),
            "--remove-plane",
            "2mm",
            "--sor",
            "16,2",
            "--mean",
            "8",
            "--voxel",
            "4mm",
            "--normals",
            "r12mm,30",
            "--covariances",
            "10",
            "--json",
        ],
        std::slice::from_ref(&out),
    );
}

#[test]
fn register_is_deterministic() {
    let d = scratch("register");
    let (t, moved) = (d.join("t.json"), d.join("moved.ply"));
    for method in ["cellscan", "gicp"] {
        same_at_1_and_2_threads(
            &[
                "register",
                &view(0),
                &view(1),
                "--method",
                method,
                "--estimate-normals",
                "--output-transform",
                s(&t),
                "-o",
                s(&moved),
                "--json",
            ],
            &[t.clone(), moved.clone()],
        );
    }
    same_at_1_and_2_threads(
        &[
            "register",
            &view(0),
            &view(1),
            "--global",
            "--voxel",
            "6mm",
            "--output-transform",
            s(&t),
            "--json",
        ],
        std::slice::from_ref(&t),
    );
}

#[test]
fn handeye_is_deterministic() {
    let d = scratch("handeye");
    let out = d.join("he.json");
    same_at_1_and_2_threads(
        &["handeye", &at("sim/handeye.json"), "-o", s(&out), "--json"],
        std::slice::from_ref(&out),
    );
}

#[test]
fn handeye_from_scans_is_deterministic() {
    let d = scratch("handeye_scans");
    let out = d.join("he.json");
    same_at_1_and_2_threads(
        &[
            "handeye",
            "--scans",
            &at("sim/viewset.json"),
            "-o",
            s(&out),
            "--json",
        ],
        std::slice::from_ref(&out),
    );
}

#[test]
fn simulate_is_deterministic() {
    let d = scratch("simulate");
    let sim = d.join("sim");
    same_at_1_and_2_threads(
        &["simulate", &at("scene.toml"), "-o", s(&sim), "--seed", "3"],
        std::slice::from_ref(&sim),
    );
    let panel = d.join("panel.ply");
    same_at_1_and_2_threads(
        &["simulate", "panel", "--points", "5000", "-o", s(&panel)],
        std::slice::from_ref(&panel),
    );
}

#[test]
fn reconstruct_is_deterministic() {
    let d = scratch("reconstruct");
    let files = [d.join("m.ply"), d.join("poses.json"), d.join("report.json")];
    same_at_1_and_2_threads(
        &[
            "reconstruct",
            &at("sim/viewset.json"),
            "-o",
            s(&files[0]),
            "--poses",
            s(&files[1]),
            "--report",
            s(&files[2]),
            "--json",
            "--quiet",
        ],
        &files,
    );
}

/// A cell of boxes on a table, its CAD (in mm, displaced) and a laser scan of it (m) in `dir`.
fn write_cell(dir: &Path) -> (PathBuf, PathBuf) {
    use cellscan_geom::{Iso3, LengthUnit, Vec3};
    use cellscan_sim::{LaserScanner, RayScene, Role, Scene, SceneObject, Shape};
    let obj = |name: &str, size: [f64; 3], xyz: [f64; 3], yaw: f64| {
        let pose = Iso3::translation(xyz[0], xyz[1], xyz[2])
            * Iso3::rotation(Vec3::z() * f64::to_radians(yaw));
        SceneObject::new(name, Role::Fixture, &Shape::Box { size }, pose).unwrap()
    };
    let scene = Scene {
        name: "boxes".into(),
        objects: vec![
            obj("table", [1.0, 0.8, 0.05], [-0.5, -0.4, -0.05], 0.0),
            obj("a", [0.25, 0.2, 0.18], [-0.3, -0.2, 0.0], 12.0),
            obj("b", [0.15, 0.3, 0.12], [0.15, -0.3, 0.0], -25.0),
            obj("c", [0.2, 0.2, 0.25], [0.0, 0.1, 0.0], 40.0),
        ],
    };
    let scanner = LaserScanner {
        azimuth_step_deg: 0.2,
        elevation_step_deg: 0.2,
        min_elevation_deg: -60.0,
        max_elevation_deg: 0.0,
        noise_m: 0.0005,
        ..LaserScanner::default()
    };
    let rays = RayScene::new(&scene);
    let mut scan = cellscan_cloud::PointCloud::default();
    for (i, xyz) in [[1.3, -1.1, 0.9], [-1.2, -1.0, 1.1]].iter().enumerate() {
        let world_from_scanner = Iso3::translation(xyz[0], xyz[1], xyz[2]);
        let mut part = scanner.scan(&rays, &world_from_scanner, i as u64);
        part.transform(&world_from_scanner);
        scan.concatenate(&cellscan_cloud::PointCloud::from_positions(part.positions));
    }
    let scan_from_cad =
        Iso3::translation(0.03, -0.04, 0.012) * Iso3::rotation(Vec3::new(0.02, -0.015, 0.05));
    let mut cad = scene.mesh_in_world();
    cad.transform(&scan_from_cad.inverse());
    let mm = cellscan_io::WriteOptions {
        unit: Some(LengthUnit::Millimetre),
        ..Default::default()
    };
    let (cad_file, scan_file) = (dir.join("cad.stl"), dir.join("scan.ply"));
    cellscan_io::write_mesh(&cad_file, &cad, &mm).unwrap();
    cellscan_io::write_cloud(&scan_file, &scan, &Default::default()).unwrap();
    (cad_file, scan_file)
}

#[test]
fn calibrate_is_deterministic() {
    let d = scratch("calibrate");
    let (cad, scan) = write_cell(&d);
    let files = [d.join("calib.json"), d.join("calib.md")];
    // The default start (identity, then the coarse search), and with the dense refinement; the
    // global registration is `register --global`'s test.
    for extra in [&[][..], &["--dense"]] {
        let mut args = vec!["calibrate", "--cad", s(&cad), "--cad-unit", "mm"];
        args.extend(["--scan", s(&scan), "-o", s(&files[0])]);
        args.extend(["--report", s(&files[1]), "--json"]);
        args.extend(extra);
        same_at_1_and_2_threads(&args, &files);
    }
}

#[test]
fn paint_is_deterministic() {
    let d = scratch("paint");
    let files = [d.join("path.json"), d.join("t.ply"), d.join("p.lua")];
    same_at_1_and_2_threads(
        &[
            "paint",
            &at("panel.ply"),
            "--spray-width",
            "80mm",
            "--overlap",
            "auto",
            "--standoff",
            "150mm",
            "--target-thickness",
            "50",
            "--robot",
            "dobot",
            "--program",
            s(&files[2]),
            "--thickness",
            s(&files[1]),
            "-o",
            s(&files[0]),
            "--json",
        ],
        &files,
    );
}

/// The small job run to the end once (at the default thread count), for the report test.
fn finished_job() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let job = fixture().join("job.toml");
        let out = threads(2, &["run", s(&job), "--quiet"]);
        assert!(out.status.success(), "{}", stderr(&out));
        fixture().join("out")
    })
}

#[test]
fn report_is_deterministic() {
    let d = scratch("report");
    let html = d.join("report.html");
    same_at_1_and_2_threads(
        &["report", s(finished_job()), "-o", s(&html)],
        std::slice::from_ref(&html),
    );
}

#[test]
fn run_is_deterministic() {
    let job = job_copy("run");
    same_at_1_and_2_threads(&["run", s(&job), "--quiet"], &[fixture().join("run_out")]);
}

#[test]
fn bag_extract_is_deterministic() {
    let d = scratch("bag");
    let bag = d.join("scan.bag");
    write_bag(&bag);
    let out = d.join("views");
    same_at_1_and_2_threads(
        &[
            "bag",
            "extract",
            s(&bag),
            "-o",
            s(&out),
            "--clouds",
            "--json",
            "--quiet",
        ],
        std::slice::from_ref(&out),
    );
}

/// A D435i-like recording of the fixture's depth images, 1 s apart.
fn write_bag(path: &Path) {
    use cellscan_bag::{
        CameraModel, Compression, FrameSpec, RecordingWriter, StreamId, StreamSpec,
    };
    let k = cellscan_io::read_intrinsics(&fixture().join("sim/depth/intrinsics.json")).unwrap();
    let mut w = RecordingWriter::create(path, Compression::Lz4, 64 * 1024).unwrap();
    let stream = w
        .add_stream(StreamSpec {
            id: StreamId {
                device: 0,
                sensor: 0,
                kind: "Depth".into(),
                index: 0,
            },
            encoding: "mono16".into(),
            fps: 30,
            camera: Some(CameraModel::pinhole(
                k.width, k.height, k.fx, k.fy, k.cx, k.cy,
            )),
            stream_from_reference: None,
        })
        .unwrap();
    w.write_option(0, 0, "Depth Units", 0.001, 0).unwrap();
    let mut depths: Vec<PathBuf> = std::fs::read_dir(fixture().join("sim/depth"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    depths.sort();
    for (i, p) in depths.iter().enumerate() {
        let depth = cellscan_io::read_depth_image(p).unwrap();
        let t_ns = 1_702_461_000_000_000_000 + 1_000_000_000 * i as u64;
        let spec = FrameSpec {
            seq: i as u32,
            stamp_ns: t_ns,
            bag_time_ns: t_ns,
            system_time_ms: None,
            depth_units: None,
        };
        w.write_depth(stream, &spec, &depth).unwrap();
    }
    w.finish().unwrap();
}
