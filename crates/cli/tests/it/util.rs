//! Helpers: run the binary, find the shared data.

use std::path::{Path, PathBuf};
use std::process::Output;

/// Runs `cellscan` with `args`.
pub fn cellscan(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_cellscan"))
        .args(args)
        .output()
        .expect("the cellscan binary runs")
}

/// stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `../shared/data` beside the repository, or `None` (and a note on stderr) when it is absent.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("{test}: skipped, ../shared/data is absent");
        None
    }
}

/// `info --json` of `path` as a JSON value; panics with stderr when the command fails.
pub fn info_json(path: &Path, extra: &[&str]) -> serde_json::Value {
    let p = path.to_str().unwrap();
    let mut args = vec!["info", p, "--json"];
    args.extend_from_slice(extra);
    let out = cellscan(&args);
    assert!(out.status.success(), "info {p} failed: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("info --json prints JSON")
}

/// A small eye-in-hand scene file: the door panel on a table with a block, `views` low-resolution
/// (212x120) views on a hemisphere, the robot's reported poses off by `arm_error` (degrees, mm).
pub fn door_on_table_scene(name: &str, views: usize, arm_error: (f64, f64)) -> String {
    format!(
        r#"
name = "{name}"
[[objects]]
name = "door"
role = "part"
shape = {{ kind = "panel", cell_m = 0.004 }}
position_m = [0.40, 0.0, 0.09]
rpy_deg = [0.0, 0.0, 90.0]
[[objects]]
name = "table_top"
shape = {{ kind = "box", size_m = [0.8, 1.0, 0.04] }}
position_m = [0.15, -0.5, -0.04]
[[objects]]
name = "block"
shape = {{ kind = "box", size_m = [0.08, 0.08, 0.08] }}
position_m = [0.36, -0.14, 0.0]
[arm]
mount = "eye_in_hand"
camera = {{ position_m = [0.0, -0.06, 0.05], rpy_deg = [0.0, 0.0, 90.0] }}
error = {{ rotation_deg = {:?}, translation_mm = {:?} }}
[camera]
width = 212
height = 120
[views]
kind = "hemisphere"
count = {views}
radius_m = 0.35
min_elevation_deg = 50.0
max_elevation_deg = 80.0
"#,
        arm_error.0, arm_error.1
    )
}
