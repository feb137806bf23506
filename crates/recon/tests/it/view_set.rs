//! View-set files: JSON and TOML, the three rigs, units, and errors that name the file and the field.

use cellscan_cloud::PointCloud;
use cellscan_geom::{Iso3, Point3f, RobotConvention, pose_difference};
use cellscan_io::{WriteOptions, write_cloud};
use cellscan_recon::{Error, Rig, ViewSet, ViewSource};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn cloud_file(dir: &Path) {
    let pts = (0..50)
        .map(|k| Point3f::new(k as f32, 2.0 * k as f32, 500.0))
        .collect();
    // Written in mm, as the set declares.
    let opts = WriteOptions {
        unit: Some(cellscan_geom::LengthUnit::Millimetre),
        ..Default::default()
    };
    let mut cloud = PointCloud::from_positions(pts);
    cloud.positions.iter_mut().for_each(|p| *p *= 0.001);
    write_cloud(&dir.join("v0.ply"), &cloud, &opts).unwrap();
}

fn close(a: &Iso3, b: &Iso3) -> bool {
    let d = pose_difference(a, b);
    d.rotation_rad < 1e-9 && d.translation_m < 1e-9
}

#[test]
fn eye_in_hand_json_with_a_vendor_convention_and_a_pose_file() {
    let dir = tempfile::tempdir().unwrap();
    cloud_file(dir.path());
    write(
        dir.path(),
        "flange1.json",
        r#"{"matrix": [[1,0,0,100],[0,1,0,0],[0,0,1,300],[0,0,0,1]]}"#,
    );
    let file = write(
        dir.path(),
        "set.json",
        r#"{"unit": "mm",
            "flange_from_camera": {"translation": [0, -60, 50], "quaternion": [0, 0, 0, 1]},
            "preprocess": {"voxel": 3, "max_depth": "1.2m"},
            "views": [
              {"name": "a", "cloud": "v0.ply", "base_from_flange": {"xyzrpy": [400, 0, 300, 180, 0, 90], "convention": "dobot"}},
              {"cloud": "v0.ply", "base_from_flange": "flange1.json"}
            ]}"#,
    );
    let set = ViewSet::load(&file).unwrap();
    let flange_from_camera = Iso3::translation(0.0, -0.06, 0.05);
    assert_eq!(
        set.rig,
        Rig::EyeInHand {
            flange_from_camera,
            world_from_base: Iso3::identity()
        }
    );
    assert_eq!(set.preprocess.voxel_m, Some(0.003));
    assert_eq!(set.preprocess.max_depth_m, 1.2);
    assert_eq!(set.preprocess.max_depth_ratio, Some(3.0), "the default");
    let base_from_flange = RobotConvention::Dobot.to_iso([0.4, 0.0, 0.3, 180.0, 0.0, 90.0]);
    assert!(close(
        &set.views[0].world_from_camera,
        &(base_from_flange * flange_from_camera)
    ));
    assert_eq!(set.views[1].name, "view1");
    let second = Iso3::translation(0.1, 0.0, 0.3) * flange_from_camera;
    assert!(close(&set.views[1].world_from_camera, &second));
    assert!(
        matches!(&set.views[0].source, ViewSource::CloudFile { path, .. } if path == &dir.path().join("v0.ply"))
    );
    let cloud = set.load_view(0).unwrap();
    assert_eq!(cloud.len(), 50);
    assert!(
        (cloud.positions[0].z - 0.5).abs() < 1e-6,
        "mm read as metres: {:?}",
        cloud.positions[0]
    );
}

#[test]
fn toml_world_poses_and_eye_to_hand() {
    let dir = tempfile::tempdir().unwrap();
    cloud_file(dir.path());
    let file = write(
        dir.path(),
        "set.toml",
        "unit = \"m\"\n[[views]]\ncloud = \"v0.ply\"\nworld_from_camera = { matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]] }\n",
    );
    let set = ViewSet::load(&file).unwrap();
    assert_eq!(set.rig, Rig::World);
    assert!(close(
        &set.views[0].world_from_camera,
        &Iso3::translation(0.0, 0.0, 0.5)
    ));
    // Eye-to-hand: the world is the flange frame, world_from_camera = flange_from_base · base_from_camera.
    let file = write(
        dir.path(),
        "e2h.json",
        r#"{"unit": "m", "base_from_camera": {"matrix": [[1,0,0,1],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
            "views": [{"cloud": "v0.ply", "base_from_flange": {"matrix": [[1,0,0,0.4],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}]}"#,
    );
    let set = ViewSet::load(&file).unwrap();
    assert!(close(
        &set.views[0].world_from_camera,
        &Iso3::translation(0.6, 0.0, 0.0)
    ));
}

fn field_error(text: &str) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    cloud_file(dir.path());
    let file = write(dir.path(), "bad.json", text);
    match ViewSet::load(&file) {
        Err(Error::Field {
            file: f,
            field,
            reason,
        }) => {
            assert_eq!(f, file);
            (field, reason)
        }
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn errors_name_the_file_and_the_field() {
    let (field, _) = field_error(
        r#"{"views": [{"cloud": "v0.ply", "world_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}]}"#,
    );
    assert_eq!(field, "unit");
    let (field, reason) = field_error(
        r#"{"unit": "mm", "views": [{"cloud": "missing.ply", "world_from_camera": "p.json"}]}"#,
    );
    assert_eq!(field, "views[0].cloud");
    assert!(reason.contains("missing.ply"), "{reason}");
    let (field, _) = field_error(
        r#"{"unit": "mm", "views": [{"cloud": "v0.ply", "world_from_camera": "nope.json"}]}"#,
    );
    assert_eq!(field, "views[0].world_from_camera");
    // A hand-eye matrix that is not rigid.
    let (field, reason) = field_error(
        r#"{"unit": "mm", "flange_from_camera": {"matrix": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
            "views": [{"cloud": "v0.ply", "base_from_flange": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}]}"#,
    );
    assert_eq!(field, "flange_from_camera");
    assert!(!reason.is_empty());
    let (field, _) = field_error(
        r#"{"unit": "mm", "flange_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
            "views": [{"cloud": "v0.ply", "world_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}]}"#,
    );
    assert_eq!(field, "views[0].world_from_camera");
    let (field, _) = field_error(r#"{"unit": "parsec", "views": []}"#);
    assert_eq!(field, "unit");
    let ratio = |r: &str| {
        format!(
            r#"{{"unit": "m", "preprocess": {{"max_depth_ratio": {r}}},
                "views": [{{"cloud": "v0.ply", "world_from_camera": {{"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}}}]}}"#
        )
    };
    let (field, reason) = field_error(&ratio("0.5"));
    assert_eq!(field, "preprocess.max_depth_ratio");
    assert!(reason.contains("0.5"), "{reason}");
    let dir = tempfile::tempdir().unwrap();
    cloud_file(dir.path());
    for (text, expected) in [("0", None), ("2.5", Some(2.5))] {
        let set = ViewSet::load(&write(dir.path(), "r.json", &ratio(text))).unwrap();
        assert_eq!(set.preprocess.max_depth_ratio, expected, "{text}");
    }
    let ray =
        |k: &str| ratio("0").replace(r#""max_depth_ratio": 0"#, &format!(r#""ray_plane_k": {k}"#));
    let (field, reason) = field_error(&ray("3"));
    assert_eq!(field, "preprocess.ray_plane_k");
    assert!(reason.contains('3'), "{reason}");
    for (text, expected) in [("0", None), ("49", Some(49))] {
        let set = ViewSet::load(&write(dir.path(), "k.json", &ray(text))).unwrap();
        assert_eq!(set.preprocess.ray_plane_k, expected, "{text}");
    }
    // Unknown fields and bad syntax are syntax errors with the file.
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "typo.json", r#"{"unit": "mm", "veiws": []}"#);
    assert!(
        matches!(ViewSet::load(&file), Err(Error::Syntax { file: f, message }) if f == file && message.contains("veiws"))
    );
}

#[test]
fn the_simulator_layout_reads_with_its_extra_fields() {
    let dir = tempfile::tempdir().unwrap();
    cloud_file(dir.path());
    write(dir.path(), "d0.png", "not read: the cloud wins");
    write(
        dir.path(),
        "cam.json",
        r#"{"fx": 100, "fy": 100, "ppx": 50, "ppy": 40, "width": 100, "height": 80}"#,
    );
    let text = r#"{"unit": "mm", "scene": "door_cell", "mount": "eye_in_hand", "frame": "camera frame",
        "intrinsics": "cam.json", "cad": {"part": "cad/part.ply"}, "scans": [],
        "flange_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
        "views": [
          {"cloud": "v0.ply", "depth": "d0.png", "camera_from_target": "t0.json",
           "base_from_flange": {"matrix": [[1,0,0,100],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
           "base_from_flange_matrix": [[1,0,0,0.1],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
          {"depth": "d0.png", "base_from_flange": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}
        ]}"#;
    let set = ViewSet::load(&write(dir.path(), "viewset.json", text)).unwrap();
    assert!(matches!(set.views[0].source, ViewSource::CloudFile { .. }));
    // The set's intrinsics serve the depth-only view.
    match &set.views[1].source {
        ViewSource::Depth { intrinsics, .. } => assert!(intrinsics.ends_with("cam.json")),
        other => panic!("{other:?}"),
    }
    assert!(close(
        &set.views[0].world_from_camera,
        &Iso3::translation(0.1, 0.0, 0.0)
    ));
    // A mount without its hand-eye transform names the missing field.
    let no_hand_eye = text.replace(
        r#""flange_from_camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},"#,
        "",
    );
    let err = ViewSet::load(&write(dir.path(), "no_he.json", &no_hand_eye)).unwrap_err();
    let text_err = err.to_string();
    assert!(
        text_err.contains("flange_from_camera") && text_err.contains("no_he.json"),
        "{text_err}"
    );
    let bad_mount = text.replace("\"eye_in_hand\"", "\"eye_on_head\"");
    let err = ViewSet::load(&write(dir.path(), "bad_mount.json", &bad_mount)).unwrap_err();
    assert!(
        matches!(err, Error::Field { ref field, .. } if field == "mount"),
        "{err}"
    );
}
