//! `cellscan bag` and `cellscan capture`: a bag made from the simulator's views extracts into a view
//! set that reconstructs exactly as the views themselves; bad recordings exit with code 2.

use crate::util::{cellscan, stderr};
use cellscan_bag::{CameraModel, Compression, FrameSpec, RecordingWriter, StreamId, StreamSpec};
use cellscan_geom::{format_pose_json, quat_to_xyzw};
use cellscan_io::DepthImage;
use cellscan_sim::{
    Mount, ViewPlan, builtin, simulate_views, write_depth_png, write_intrinsics_json,
};
use serde_json::{Value, json};
use std::path::Path;

fn depth_id() -> StreamId {
    StreamId {
        device: 0,
        sensor: 0,
        kind: "Depth".into(),
        index: 0,
    }
}

fn run_ok(args: &[&str]) -> Vec<u8> {
    let out = cellscan(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    out.stdout
}

fn poses(path: &Path) -> Vec<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["views"].as_array().unwrap().clone()
}

#[test]
fn a_simulated_recording_reconstructs_like_its_views() {
    let mut sim = builtin("door_cell").unwrap();
    sim.camera.intrinsics = sim.camera.intrinsics.scaled(212, 120);
    sim.plan = ViewPlan::Hemisphere {
        count: 4,
        radius_m: 0.35,
        min_elevation_deg: 50.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    let set = simulate_views(&sim, 7).unwrap();
    let Mount::EyeInHand { flange_from_camera } = set.mount else {
        panic!("eye-in-hand")
    };
    let k = sim.camera.intrinsics;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The views themselves, as a view set of depth PNGs.
    std::fs::create_dir_all(d.join("views")).unwrap();
    write_intrinsics_json(&d.join("views/intrinsics.json"), &k, 0.001).unwrap();
    let mut entries = Vec::new();
    for (i, v) in set.views.iter().enumerate() {
        write_depth_png(&d.join(format!("views/d{i}.png")), &v.frame, 0.001).unwrap();
        let pose: Value =
            serde_json::from_str(&format_pose_json(&v.base_from_flange_reported, None)).unwrap();
        entries.push(json!({ "name": format!("frame_{i:06}"), "depth": format!("d{i}.png"), "intrinsics": "intrinsics.json", "depth_scale": 0.001, "base_from_flange": pose }));
    }
    let hand_eye: Value =
        serde_json::from_str(&format_pose_json(&flange_from_camera, None)).unwrap();
    let own = json!({ "unit": "m", "flange_from_camera": hand_eye, "views": entries });
    std::fs::write(d.join("views/viewset.json"), own.to_string()).unwrap();
    // The same views recorded as a D435i bag 2 s apart, with the robot's log in mm.
    let bag = d.join("scan.bag");
    let mut w = RecordingWriter::create(&bag, Compression::Lz4, 256 * 1024).unwrap();
    let camera = CameraModel::pinhole(k.width, k.height, k.fx, k.fy, k.ppx, k.ppy);
    let s = w
        .add_stream(StreamSpec {
            id: depth_id(),
            encoding: "mono16".into(),
            fps: 30,
            camera: Some(camera),
            stream_from_reference: None,
        })
        .unwrap();
    w.write_option(0, 0, "Depth Units", 0.001, 0).unwrap();
    let mut log = String::from("time,x,y,z,qx,qy,qz,qw\n");
    for (i, v) in set.views.iter().enumerate() {
        let t_ns = 1_702_461_000_000_000_000 + 2_000_000_000 * i as u64;
        let depth = DepthImage {
            width: k.width,
            height: k.height,
            data: v.frame.to_units(0.001),
        };
        w.write_depth(
            s,
            &FrameSpec {
                seq: i as u32,
                stamp_ns: t_ns,
                bag_time_ns: t_ns,
                system_time_ms: None,
                depth_units: None,
            },
            &depth,
        )
        .unwrap();
        let p = v.base_from_flange_reported;
        let (q, t) = (quat_to_xyzw(&p.rotation), p.translation.vector * 1e3);
        log += &format!(
            "{:.3},{},{},{},{},{},{},{}\n",
            t_ns as f64 * 1e-9 + 0.012,
            t.x,
            t.y,
            t.z,
            q[0],
            q[1],
            q[2],
            q[3]
        );
    }
    w.finish().unwrap();
    std::fs::write(d.join("robot.csv"), log).unwrap();
    std::fs::write(
        d.join("hand_eye.json"),
        format_pose_json(&flange_from_camera, None),
    )
    .unwrap();
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();

    let info: Value =
        serde_json::from_slice(&run_ok(&["bag", "info", &p("scan.bag"), "--json"])).unwrap();
    assert_eq!(info["streams"][0]["stream"], "/device_0/sensor_0/Depth_0");
    assert_eq!(info["streams"][0]["frames"], 4);
    assert_eq!(info["streams"][0]["depth_units_m"], 0.001);
    assert_eq!(info["streams"][0]["size"], json!([212, 120]));
    let text = String::from_utf8(run_ok(&["bag", "info", &p("scan.bag")])).unwrap();
    assert!(
        text.contains("depth units 0.001 m") && text.contains("mono16 212x120 @ 30 fps  4 frames"),
        "{text}"
    );

    let out = run_ok(&[
        "bag",
        "extract",
        &p("scan.bag"),
        "-o",
        &p("out"),
        "--robot-poses",
        &p("robot.csv"),
        "--pose-unit",
        "mm",
        "--hand-eye",
        &p("hand_eye.json"),
        "--json",
    ]);
    let report: Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(report["views"], 4);
    for (set_file, model, poses_file) in [
        ("views/viewset.json", "own.ply", "own_poses.json"),
        ("out/viewset.json", "bag.ply", "bag_poses.json"),
    ] {
        run_ok(&[
            "reconstruct",
            &p(set_file),
            "-o",
            &p(model),
            "--poses",
            &p(poses_file),
            "--quiet",
        ]);
    }
    let (own, from_bag) = (
        poses(&d.join("own_poses.json")),
        poses(&d.join("bag_poses.json")),
    );
    assert_eq!(own.len(), 4);
    for (a, b) in own.iter().zip(&from_bag) {
        assert_eq!(a["name"], b["name"]);
        let (ma, mb) = (
            a["world_from_camera"]["matrix"].as_array().unwrap(),
            b["world_from_camera"]["matrix"].as_array().unwrap(),
        );
        for r in 0..3 {
            for c in 0..4 {
                let (x, y) = (ma[r][c].as_f64().unwrap(), mb[r][c].as_f64().unwrap());
                // The starts differ in their last bits (the pose log's text round trip); the pair
                // ICP stops at steps of 1e-2 voxel (30 um at the 3 mm default), so two runs from
                // such starts agree to well within that, not to the last bit.
                assert!((x - y).abs() < 1e-5, "{}: ({r}, {c}) {x} vs {y}", a["name"]);
            }
        }
    }

    // A tolerance below the log's 12 ms offset skips every frame, each named.
    let out = cellscan(&[
        "bag",
        "extract",
        &p("scan.bag"),
        "-o",
        &p("out2"),
        "--robot-poses",
        &p("robot.csv"),
        "--pose-unit",
        "mm",
        "--hand-eye",
        &p("hand_eye.json"),
        "--pose-tolerance",
        "5ms",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(
        e.contains("frame 3 (seq 3") && e.contains("no robot pose within 5.0 ms (nearest 12.0 ms)"),
        "{e}"
    );
}

#[test]
fn bad_recordings_and_arguments_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();
    // A bag with a color stream only.
    let mut w = RecordingWriter::create(&d.join("color.bag"), Compression::Bz2, 10_000).unwrap();
    let c = w
        .add_stream(StreamSpec {
            id: StreamId {
                device: 0,
                sensor: 1,
                kind: "Color".into(),
                index: 0,
            },
            encoding: "rgb8".into(),
            fps: 30,
            camera: Some(CameraModel::pinhole(4, 2, 3.0, 3.0, 1.5, 0.5)),
            stream_from_reference: None,
        })
        .unwrap();
    let img = cellscan_io::ColorImage {
        width: 4,
        height: 2,
        rgb: vec![[9, 9, 9]; 8],
    };
    w.write_color(
        c,
        &FrameSpec {
            seq: 0,
            stamp_ns: 5,
            bag_time_ns: 5,
            system_time_ms: None,
            depth_units: None,
        },
        &img,
    )
    .unwrap();
    w.finish().unwrap();
    std::fs::write(d.join("junk.bag"), b"#ROSBAG V2.0\n\x05\x00\x00\x00").unwrap();
    std::fs::write(
        d.join("robot.csv"),
        "time,x,y,z,qx,qy,qz,qw\n1,0,0,0,0,0,0,1\n",
    )
    .unwrap();
    for (args, what) in [
        (
            vec!["bag", "extract", &p("color.bag"), "-o", &p("o")],
            "no depth stream",
        ),
        (vec!["bag", "info", &p("junk.bag")], "byte 13"),
        (vec!["bag", "info", &p("missing.bag")], "missing.bag"),
        (
            vec![
                "bag",
                "extract",
                &p("color.bag"),
                "-o",
                &p("o"),
                "--robot-poses",
                &p("robot.csv"),
            ],
            "--robot-poses needs --hand-eye",
        ),
        (
            vec![
                "bag",
                "extract",
                &p("color.bag"),
                "-o",
                &p("o"),
                "--frames",
                "5..2",
            ],
            "--frames",
        ),
        (
            vec![
                "bag",
                "extract",
                &p("color.bag"),
                "-o",
                &p("o"),
                "--pose-tolerance",
                "fast",
            ],
            "not a duration",
        ),
        (vec!["capture", "-o", &p("cap.bag")], "realsense"),
    ] {
        let out = cellscan(&args);
        let e = stderr(&out);
        if args[0] == "capture" && cfg!(feature = "realsense") {
            continue;
        }
        assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(what), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}
