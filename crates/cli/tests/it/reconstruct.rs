//! `cellscan reconstruct` on a folder written by `cellscan simulate`, and its bad input.

use crate::util::{cellscan, stderr};
use cellscan_geom::{Iso3, pose_difference};
use serde_json::{Value, json};
use std::path::Path;

/// A small eye-in-hand cell: 4 views, the robot 0.3° / 2 mm off.
fn small_door_scene() -> String {
    crate::util::door_on_table_scene("small_door", 4, (0.3, 2.0))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Simulates the scene into `dir/sim` and returns the view set's path.
fn simulate(dir: &Path) -> std::path::PathBuf {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, small_door_scene()).unwrap();
    let sim = dir.join("sim");
    let out = cellscan(&["simulate", s(&scene), "-o", s(&sim), "--seed", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    sim.join("viewset.json")
}

/// The simulator's view set with what the reconstruction needs and the simulator does not (yet)
/// write added: the unit and the hand-eye transform (here the true one, from `truth/`).
fn completed(viewset: &Path) -> std::path::PathBuf {
    let mut set: Value = serde_json::from_str(&std::fs::read_to_string(viewset).unwrap()).unwrap();
    if set.get("unit").is_none() {
        set["unit"] = json!("m");
    }
    if set.get("flange_from_camera").is_none() {
        set["flange_from_camera"] = json!("truth/flange_from_camera.json");
        set["world_from_base"] = json!("truth/world_from_base.json");
    }
    let path = viewset.with_file_name("viewset_complete.json");
    std::fs::write(&path, serde_json::to_string_pretty(&set).unwrap()).unwrap();
    path
}

fn read_pose(path: &Path) -> Iso3 {
    cellscan_io::read_pose_file(path)
        .unwrap()
        .in_metres(cellscan_geom::LengthUnit::Metre)
}

#[test]
fn a_simulated_view_set_reconstructs_with_poses_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let set = completed(&simulate(dir.path()));
    let sim = set.parent().unwrap();
    let (model, poses, report) = (
        dir.path().join("model.ply"),
        dir.path().join("poses.json"),
        dir.path().join("report.json"),
    );
    let out = cellscan(&[
        "reconstruct",
        s(&set),
        "-o",
        s(&model),
        "--poses",
        s(&poses),
        "--report",
        s(&report),
        "--require-connected",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Not a terminal: no progress bar on stderr.
    assert!(!stderr(&out).contains('['), "{}", stderr(&out));
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    let written: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(printed["views"], written["views"]);
    assert_eq!(written["views"].as_array().unwrap().len(), 4);
    assert!(written["model_points"].as_u64().unwrap() > 1000);
    let cloud = cellscan_io::read_cloud(&model, &Default::default()).unwrap();
    assert_eq!(
        cloud.len() as u64,
        written["model_points"].as_u64().unwrap()
    );
    assert!(cloud.normals.is_some());
    // The refined poses: in the view order, each a pose object, relative poses nearer the truth
    // than the robot's.
    let poses: Value = serde_json::from_str(&std::fs::read_to_string(&poses).unwrap()).unwrap();
    let views = poses["views"].as_array().unwrap();
    assert_eq!(views.len(), 4);
    let refined: Vec<Iso3> = views
        .iter()
        .map(|v| {
            cellscan_geom::parse_pose(&v["world_from_camera"].to_string())
                .unwrap()
                .in_metres(cellscan_geom::LengthUnit::Millimetre)
        })
        .collect();
    let truth: Vec<Iso3> = (0..4)
        .map(|k| read_pose(&sim.join(format!("truth/world_from_camera_{k:03}.json"))))
        .collect();
    let flange_from_camera = read_pose(&sim.join("truth/flange_from_camera.json"));
    let world_from_base = read_pose(&sim.join("truth/world_from_base.json"));
    let start: Vec<Iso3> = (0..4)
        .map(|k| {
            world_from_base
                * read_pose(&sim.join(format!("poses/base_from_flange_{k:03}.json")))
                * flange_from_camera
        })
        .collect();
    let worst = |p: &[Iso3]| {
        (1..4)
            .map(|k| {
                let d = pose_difference(&(p[0].inverse() * p[k]), &(truth[0].inverse() * truth[k]));
                d.translation_m + 0.35 * d.rotation_rad
            })
            .fold(0.0, f64::max)
    };
    let (before, after) = (worst(&start), worst(&refined));
    assert!(after < before, "before {before} m, after {after} m");
    assert!(after < 0.003, "{after} m");
}

#[test]
fn a_missing_view_file_names_the_view_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("views.json");
    std::fs::write(
        &set,
        r#"{"unit": "mm", "views": [
            {"name": "front", "cloud": "front.ply", "world_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}]}"#,
    )
    .unwrap();
    let model = dir.path().join("model.ply");
    let out = cellscan(&["reconstruct", s(&set), "-o", s(&model)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("views[0].cloud") && err.contains("front.ply"),
        "{err}"
    );
    assert!(!model.exists());
    // A cloud file that does not parse: the view and the file are named.
    std::fs::write(dir.path().join("front.ply"), "ply\nformat nonsense\n").unwrap();
    let out = cellscan(&["reconstruct", s(&set), "-o", s(&model)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("view 0 (front)") && err.contains("front.ply"),
        "{err}"
    );
    assert!(!model.exists());
}

#[test]
fn unknown_anchors_units_and_isolated_views_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(dir.path());
    let set = completed(&sim);
    let model = dir.path().join("model.ply");
    let out = cellscan(&["reconstruct", s(&set), "-o", s(&model), "--anchor", "nope"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--anchor nope"), "{}", stderr(&out));
    // Without a declared unit, the set is refused.
    let mut json: Value = serde_json::from_str(&std::fs::read_to_string(&set).unwrap()).unwrap();
    json.as_object_mut().unwrap().remove("unit");
    let no_unit = dir.path().join("sim/no_unit.json");
    std::fs::write(&no_unit, json.to_string()).unwrap();
    let out = cellscan(&["reconstruct", s(&no_unit), "-o", s(&model)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("unit"), "{}", stderr(&out));
    // A view moved 10 m away overlaps nothing: an error with --require-connected.
    let mut json: Value = serde_json::from_str(&std::fs::read_to_string(&set).unwrap()).unwrap();
    json["views"][3]["base_from_flange"] =
        json!({"matrix": [[1,0,0,10],[0,1,0,0],[0,0,1,0],[0,0,0,1]]});
    json["views"][3]["name"] = json!("far");
    let far = dir.path().join("sim/far.json");
    std::fs::write(&far, json.to_string()).unwrap();
    let out = cellscan(&[
        "reconstruct",
        s(&far),
        "-o",
        s(&model),
        "--require-connected",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("far"), "{}", stderr(&out));
    assert!(!model.exists());
    // Without it, the view is reported isolated and the rest is reconstructed.
    let out = cellscan(&["reconstruct", s(&far), "-o", s(&model), "--json", "-q"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["views"][3]["isolated"], json!(true));
    assert_eq!(report["views"][0]["isolated"], json!(false));
}
