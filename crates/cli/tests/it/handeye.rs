//! `cellscan handeye` on exact synthetic stations, the camodocal pairs and simulated scans.

use crate::util::{cellscan, shared_data, stderr};
use cellscan_geom::{Iso3, Vec3, pose_difference};

#[test]
fn recovers_a_known_flange_from_camera() {
    let flange_from_camera = Iso3::new(Vec3::new(0.02, -0.05, 0.09), Vec3::new(0.1, -0.2, 0.3));
    let base_from_target = Iso3::new(Vec3::new(0.6, 0.1, 0.0), Vec3::new(0.0, 0.0, 0.5));
    let stations: Vec<String> = [
        [0.3, 0.1, 0.0],
        [-0.2, 0.3, 0.5],
        [0.1, -0.4, 1.0],
        [0.5, 0.2, -0.7],
        [-0.4, -0.1, 0.3],
    ]
    .iter()
    .enumerate()
    .map(|(i, w)| {
        let base_from_flange = Iso3::new(
            Vec3::new(0.4, 0.05 * i as f64, 0.5),
            Vec3::new(w[0], w[1], w[2]),
        );
        let camera_from_target =
            (base_from_flange * flange_from_camera).inverse() * base_from_target;
        format!(
            r#"{{"base_from_flange": {}, "camera_from_target": {}}}"#,
            cellscan_geom::format_pose_json(&base_from_flange, None),
            cellscan_geom::format_pose_json(&camera_from_target, None)
        )
    })
    .collect();
    let dir = tempfile::tempdir().unwrap();
    let pairs = dir.path().join("pairs.json");
    std::fs::write(
        &pairs,
        format!(r#"{{"stations": [{}]}}"#, stations.join(",")),
    )
    .unwrap();
    let out_path = dir.path().join("he.json");
    let out = cellscan(&[
        "handeye",
        pairs.to_str().unwrap(),
        "--method",
        "all",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    let x = cellscan_geom::parse_pose(&json["result"]["flange_from_camera"].to_string())
        .unwrap()
        .a_from_b;
    let d = pose_difference(&x, &flange_from_camera);
    assert!(d.rotation_rad < 1e-6 && d.translation_m < 1e-6, "{d:?}");
    assert_eq!(json["solutions"].as_array().unwrap().len(), 6);
}

#[test]
fn camodocal_pairs_read_and_bad_input_is_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.json");
    std::fs::write(&one, r#"{"stations": [{"base_from_flange": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}, "camera_from_target": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0.5],[0,0,0,1]]}}]}"#).unwrap();
    let out = cellscan(&["handeye", one.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = cellscan(&["handeye", one.to_str().unwrap(), "--method", "magic"]);
    assert_eq!(out.status.code(), Some(2));
    let Some(data) = shared_data("camodocal_pairs_read") else {
        return;
    };
    let yml = data.join("handeye_camodocal/TransformPairsInput.yml");
    let out = cellscan(&["handeye", yml.to_str().unwrap(), "--eye-to-hand", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["stations"].as_array().unwrap().len(), 42);
    assert!(json["result"]["flange_from_target"]["matrix"].is_array());
    assert_eq!(json["noise"]["model"], "per-axis");
    // The text form names the noise and the rejected stations (4, 6 and 36, each also a warning).
    let out = cellscan(&["handeye", yml.to_str().unwrap(), "--eye-to-hand"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("noise (per-axis): target poses") && text.contains("3 stations rejected"),
        "{text}"
    );
    assert!(text.contains("station 36 is an outlier"), "{text}");
    // --noise forces a model; an unknown one is exit code 2 naming it.
    let out = cellscan(&[
        "handeye",
        yml.to_str().unwrap(),
        "--eye-to-hand",
        "--noise",
        "with-robot",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["noise"]["model"], "with-robot");
    assert!(json["noise"]["robot_rotation_sigma_deg"].is_number());
    let out = cellscan(&["handeye", yml.to_str().unwrap(), "--noise", "bogus"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--noise bogus"), "{}", stderr(&out));
}

/// An eye-in-hand cell for `--scans`: 8 views, the robot's poses exact (its error would go
/// straight into X).
fn scan_scene() -> String {
    crate::util::door_on_table_scene("handeye_scans", 8, (0.0, 0.0))
}

fn path_str(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

fn pose_json(a_from_b: &Iso3) -> serde_json::Value {
    serde_json::from_str(&cellscan_geom::format_pose_json(a_from_b, None)).unwrap()
}

/// Simulates [`scan_scene`] into `dir/sim`; returns its view set (as JSON) and the true
/// `flange_from_camera`.
fn simulated_views(dir: &std::path::Path) -> (serde_json::Value, Iso3) {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scan_scene()).unwrap();
    let sim = dir.join("sim");
    let out = cellscan(&[
        "simulate",
        path_str(&scene),
        "-o",
        path_str(&sim),
        "--seed",
        "3",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let set: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim.join("viewset.json")).unwrap()).unwrap();
    let truth = cellscan_io::read_pose_file(&sim.join("truth/flange_from_camera.json"))
        .unwrap()
        .in_metres(cellscan_geom::LengthUnit::Metre);
    (set, truth)
}

/// Writes `set` beside the simulator's view set (its relative paths stay valid).
fn write_views(dir: &std::path::Path, name: &str, set: &serde_json::Value) -> std::path::PathBuf {
    let path = dir.join("sim").join(name);
    std::fs::write(&path, serde_json::to_string_pretty(set).unwrap()).unwrap();
    path
}

#[test]
fn scans_recover_a_simulated_flange_from_camera_and_bad_views_are_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let (mut set, truth) = simulated_views(dir.path());
    // A mounting drawing 1.8 degrees and 9.8 mm off.
    let guess = truth
        * Iso3::new(
            Vec3::new(0.006, -0.005, 0.006),
            Vec3::new(0.018, -0.013, 0.018),
        );
    let start = pose_difference(&guess, &truth);
    assert!(start.rotation_rad.to_degrees() > 1.5 && start.translation_m > 0.009);
    set["flange_from_camera"] = pose_json(&guess);
    let views = write_views(dir.path(), "guess.json", &set);
    let out_path = dir.path().join("he.json");
    let out = cellscan(&[
        "handeye",
        "--scans",
        path_str(&views),
        "--voxel",
        "0.006",
        "-o",
        path_str(&out_path),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(json["mount"], "eye_in_hand", "{json}");
    assert_eq!(json["views_used"].as_array().unwrap().len(), 8, "{json}");
    let x = cellscan_geom::parse_pose(&json["result"]["flange_from_camera"].to_string())
        .unwrap()
        .a_from_b;
    let d = pose_difference(&x, &truth);
    eprintln!(
        "handeye --scans: {:.4} deg {:.3} mm from the truth (start {:.2} deg {:.2} mm)",
        d.rotation_rad.to_degrees(),
        d.translation_m * 1e3,
        start.rotation_rad.to_degrees(),
        start.translation_m * 1e3
    );
    assert!(
        d.rotation_rad.to_degrees() < 0.2 && d.translation_m < 0.001,
        "{d:?}"
    );

    // Fewer than 3 views.
    let mut two = set.clone();
    two["views"] = serde_json::Value::Array(set["views"].as_array().unwrap()[..2].to_vec());
    let two = write_views(dir.path(), "two.json", &two);
    let out = cellscan(&["handeye", "--scans", path_str(&two)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("2 views, at least 3"),
        "{}",
        stderr(&out)
    );

    // A view whose cloud file is missing: named.
    let mut missing = set.clone();
    missing["views"][3]["cloud"] = "views/gone_003.ply".into();
    let missing = write_views(dir.path(), "missing.json", &missing);
    let out = cellscan(&["handeye", "--scans", path_str(&missing)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("gone_003.ply") && stderr(&out).contains("views[3]"),
        "{}",
        stderr(&out)
    );
}
