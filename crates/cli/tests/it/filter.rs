//! `cellscan filter`: steps in order, the table scene's mug, errors that name the step.

use crate::util::{cellscan, shared_data, stderr};

#[test]
fn table_scene_loses_its_table_and_keeps_the_mug() {
    let Some(data) = shared_data("table_scene_loses_its_table_and_keeps_the_mug") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("mug.ply");
    let out = cellscan(&[
        "filter",
        data.join("pcl/table_scene_mug_stereo_textured.pcd")
            .to_str()
            .unwrap(),
        "--crop-range",
        "0,1.5m",
        "--voxel",
        "5mm",
        "--remove-plane",
        "1cm",
        "--largest-cluster",
        "2cm",
        "-o",
        out_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps = report["steps"].as_array().unwrap();
    let names: Vec<&str> = steps.iter().map(|s| s["step"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "--crop-range 0,1.5m",
            "--voxel 5mm",
            "--remove-plane 1cm",
            "--largest-cluster 2cm"
        ]
    );
    for pair in steps.windows(2) {
        assert_eq!(pair[0]["points_out"], pair[1]["points_in"]);
    }
    let mug = cellscan_io::read_cloud(&out_path, &Default::default()).unwrap();
    let size = mug.aabb().unwrap().extent();
    assert!(
        size.iter().all(|&s| (0.05..0.16).contains(&s)),
        "mug-sized: {size:?}"
    );
    assert!(mug.colors.is_some());
}

#[test]
fn panel_through_the_thesis_pipeline_gets_normals() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("raw.ply");
    let clean = dir.path().join("clean.pcd");
    assert!(
        cellscan(&[
            "simulate",
            "panel",
            "--points",
            "20000",
            "-o",
            raw.to_str().unwrap()
        ])
        .status
        .success()
    );
    let out = cellscan(&[
        "filter",
        raw.to_str().unwrap(),
        "--voxel",
        "4mm",
        "--mean",
        "10",
        "--sor",
        "20,2.0",
        "--normals",
        "20",
        "-o",
        clean.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let cloud = cellscan_io::read_cloud(&clean, &Default::default()).unwrap();
    assert!(cloud.len() < 20000 && cloud.len() > 5000, "{}", cloud.len());
    // The panel faces +z and the sensor (frame origin) is below it: normals point to the origin.
    let normals = cloud.normals.as_ref().unwrap();
    let towards_origin = cloud
        .positions
        .iter()
        .zip(normals)
        .filter(|(p, n)| n.dot(&(-p.coords)) >= 0.0)
        .count();
    assert_eq!(towards_origin, cloud.len());
}

#[test]
fn a_step_that_empties_the_cloud_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("raw.ply");
    let out_path = dir.path().join("out.ply");
    assert!(
        cellscan(&[
            "simulate",
            "panel",
            "--points",
            "500",
            "-o",
            raw.to_str().unwrap()
        ])
        .status
        .success()
    );
    let out = cellscan(&[
        "filter",
        raw.to_str().unwrap(),
        "--voxel",
        "1cm",
        "--crop-box",
        "1,1,1,2,2,2",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("step 2 (--crop-box 1,1,1,2,2,2)"),
        "{}",
        stderr(&out)
    );
    assert!(!out_path.exists());
    for bad in [
        &["--voxel", "0"][..],
        &["--sor", "20"][..],
        &["--normals", "5000"][..],
        &[][..],
    ] {
        let out = cellscan(
            &[
                &[
                    "filter",
                    raw.to_str().unwrap(),
                    "-o",
                    out_path.to_str().unwrap(),
                ][..],
                bad,
            ]
            .concat(),
        );
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {}", stderr(&out));
        assert!(!out_path.exists());
    }
}

/// RMS distance of the points within 1 cm of the largest plane (seeded RANSAC) to it, metres.
fn table_thickness_m(cloud: &cellscan_cloud::PointCloud) -> f64 {
    let params = cellscan_filter::PlaneSegmentationParams {
        distance_threshold_m: 0.01,
        ..Default::default()
    };
    cellscan_filter::segment_plane(cloud, &params)
        .unwrap()
        .rmse_m
}

#[test]
fn the_ray_plane_step_keeps_a_real_stereo_scene_whole() {
    let Some(data) = shared_data("the_ray_plane_step_keeps_a_real_stereo_scene_whole") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |steps: &[&str], name: &str| {
        let out_path = dir.path().join(name);
        let input = data.join("pcl/table_scene_mug_stereo_textured.pcd");
        let mut args = vec!["filter", input.to_str().unwrap(), "--crop-range", "0,1.5m"];
        args.extend(steps);
        args.extend(["-o", out_path.to_str().unwrap(), "--json"]);
        let out = cellscan(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let cloud = cellscan_io::read_cloud(&out_path, &Default::default()).unwrap();
        (cloud, report)
    };
    let (raw, _) = run(&[], "raw.ply");
    let (filtered, report) = run(&["--ray-plane", "49,r1cm"], "filtered.ply");
    assert_eq!(
        raw.len(),
        filtered.len(),
        "the filter moves points, never drops them"
    );
    let note = report["steps"][1]["note"].as_str().unwrap();
    // Measured: 138901 of 139897 moved, median 0.231 mm; the table's RMS about its plane 1.01 ->
    // 0.97 mm. This camera's disparity is smoothed already (block matching), so what is left is
    // correlated over more pixels than the filter's 7 x 7 and it changes little; it must not
    // thicken the table, or bridge the depth edge between the mug and the table.
    let median_mm: f64 = note
        .split("median ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect(note);
    assert!(median_mm < 1.0, "{note}");
    let (before, after) = (table_thickness_m(&raw), table_thickness_m(&filtered));
    assert!(after <= before * 1.02, "{before} -> {after}");
    let steps = [
        "--ray-plane",
        "49,r1cm",
        "--voxel",
        "5mm",
        "--remove-plane",
        "1cm",
        "--largest-cluster",
        "2cm",
    ];
    let (mug, _) = run(&steps, "mug.ply");
    let size = mug.aabb().unwrap().extent();
    assert!(
        size.iter().all(|&s| (0.05..0.16).contains(&s)),
        "mug-sized: {size:?}"
    );
}
