//! `cellscan demo` end to end on a smaller scene: the built-in door cell with 8 camera views instead
//! of 12. Every stage runs, and every stage's answer is checked against the simulator's truth by the
//! demo's own goals (hand-eye under 0.5° and 2 mm, every view under 0.2° and 1 mm, calibration under
//! 0.5 mm, film spread under 10 %), which this test reads back from `truth_check.json`.

use crate::util::{cellscan, stderr};

#[test]
fn the_demo_on_a_smaller_door_cell_meets_every_stage_goal() {
    let dir = tempfile::tempdir().unwrap();
    let door_cell = include_str!("../../../sim/scenes/door_cell.toml");
    assert!(
        door_cell.contains("count = 12"),
        "the door cell's view count moved"
    );
    let scene = dir.path().join("small_door_cell.toml");
    std::fs::write(&scene, door_cell.replacen("count = 12", "count = 8", 1)).unwrap();
    let out = dir.path().join("demo");
    let run = cellscan(&[
        "demo",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let text = stderr(&run);
    assert!(run.status.success(), "{text}");
    let check: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("out").join("truth_check.json")).unwrap())
            .unwrap();
    let goals = check["goals"].as_array().unwrap();
    let stages: Vec<&str> = goals.iter().map(|g| g["stage"].as_str().unwrap()).collect();
    assert_eq!(
        stages,
        ["hand-eye", "reconstruction", "calibration", "paint"],
        "{text}"
    );
    for g in goals {
        assert_eq!(g["met"], true, "{}: {}", g["stage"], g["measured"]);
    }
    assert!(out.join("out").join("report.html").is_file());
    assert!(
        out.join("out").join("paint").join("program.lua").is_file(),
        "{text}"
    );
}
