//! Integration tests of cellscan-geom through its public API, on published poses.

mod hostile;

use cellscan_geom::{
    LengthUnit, PoseError, RobotConvention, format_pose_json, parse_pose, pose_difference,
};

/// `<repo root>/../shared/data`, or `None` (the caller prints that it skips).
fn shared_data() -> Option<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    dir.is_dir().then_some(dir)
}

#[test]
fn pcl_icp_answer_is_6_5_degrees_and_3_9_mm_from_the_stanford_ground_truth() {
    // ../shared/data/pcl/README.md: PCL's test_registration.cpp expects this bun0 -> bun4 ICP result
    // (4-digit print), while Stanford's bun.conf gives the ground truth below; the README states
    // "PCL's expected ICP answer is 6.5° and 3.9 mm away from this ground truth" (we get 6.55° and 3.87 mm).
    let pcl = "[[ 0.8806,  0.03648, -0.4724,  0.03453],
                [-0.02354, 0.9992,   0.03326, -0.001519],
                [ 0.4732, -0.01817,  0.8808,  0.04116],
                [ 0, 0, 0, 1]]";
    let truth = "[[ 0.82635,  0.00414, -0.56314,  0.03684],
                  [-0.01060,  0.99991, -0.00821, -0.00026],
                  [ 0.56306,  0.01275,  0.82632,  0.03832],
                  [ 0, 0, 0, 1]]";
    let pcl = parse_pose(pcl).unwrap().a_from_b;
    let truth = parse_pose(truth).unwrap().a_from_b;
    let d = pose_difference(&pcl, &truth);
    assert!((d.rotation_rad.to_degrees() - 6.5).abs() < 0.1, "{d:?}");
    assert!((d.translation_m * 1000.0 - 3.9).abs() < 0.05, "{d:?}");
}

#[test]
fn every_redwood_trajectory_pose_is_rigid_and_round_trips() {
    // Open3D's trajectory.log: a "i j n" header line, then a 4x4 row-major camera pose.
    let Some(data) = shared_data() else {
        println!("skipped: ../shared/data is absent");
        return;
    };
    let path = data.join("open3d/RGBD_redwood_livingroom1/trajectory.log");
    let Ok(text) = std::fs::read_to_string(&path) else {
        println!("skipped: {} is absent", path.display());
        return;
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(
        lines.len() >= 10 && lines.len().is_multiple_of(5),
        "{} lines",
        lines.len()
    );
    for block in lines.chunks(5) {
        let matrix = block[1..].join("\n");
        let world_from_camera = parse_pose(&matrix)
            .unwrap_or_else(|e| panic!("pose {}: {e}", block[0]))
            .a_from_b;
        let json = format_pose_json(&world_from_camera, Some(LengthUnit::Metre));
        let back = parse_pose(&json).unwrap();
        let d = pose_difference(&back.a_from_b, &world_from_camera);
        assert!(d.rotation_rad < 1e-15 && d.translation_m == 0.0, "{d:?}");
        for c in ["kuka", "ur", "dobot", "abb"] {
            let c: RobotConvention = c.parse().unwrap();
            let again = c.to_iso(c.from_iso(&world_from_camera));
            assert!(pose_difference(&again, &world_from_camera).rotation_rad < 1e-9);
        }
    }
}

#[test]
fn a_kuka_pose_file_in_millimetres_reads_in_metres() {
    // A KRL frame {X 280, Y 0, Z -10, A 30, B 90, C 0} ("Hello, ABC!" KRL example) as a pose file.
    let text = r#"{"xyzrpy": [280, 0, -10, 30, 90, 0], "convention": "kuka", "unit": "mm", "note": "tool"}"#;
    let file = parse_pose(text).unwrap();
    let base_from_tool = file.in_metres(LengthUnit::Metre);
    assert_eq!(base_from_tool.translation.vector.x, 0.28);
    assert_eq!(base_from_tool.translation.vector.z, -0.01);
    // B = 90° sends the tool's z axis along the base's x... with A = 30° turning it about z first.
    let z = base_from_tool.rotation * cellscan_geom::Vec3::z();
    let want = cellscan_geom::Vec3::new(30f64.to_radians().cos(), 30f64.to_radians().sin(), 0.0);
    assert!((z - want).norm() < 1e-12, "{z:?}");
    let err = parse_pose(r#"{"xyzrpy": [280, 0, -10, 30, 90], "convention": "kuka"}"#).unwrap_err();
    assert!(
        matches!(err, PoseError::Field { ref field, .. } if field == "xyzrpy"),
        "{err}"
    );
}
