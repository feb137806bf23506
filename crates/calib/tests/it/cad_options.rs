//! The CAD calibration's options on the simulated cell of `cad_sim` (two laser stations, 0.5 mm
//! noise): `dense` refinement, `with_scale` (a CAD drawn at the wrong scale), and the global start
//! (no guess at all, the CAD 0.4 m and 40° away).

use super::cad_sim::{cad_from_world, cell_scene, displacement, error, laser_scan};
use cellscan_calib::{CadParams, CadStart, calibrate_to_cad};
use cellscan_cloud::PointCloud;
use cellscan_geom::Iso3;
use std::sync::OnceLock;

const STATIONS: [[f64; 3]; 2] = [[1.3, -1.1, 0.9], [-1.2, -1.0, 1.1]];

/// The scan of the cell (world frame), made once for the tests of this file.
fn scan() -> &'static PointCloud {
    static SCAN: OnceLock<PointCloud> = OnceLock::new();
    SCAN.get_or_init(|| laser_scan(&cell_scene(), &STATIONS, 0.0005, 0.12, 41))
}

#[test]
fn dense_refinement_keeps_the_goal_and_says_what_it_did() {
    let truth = displacement(0.04, 3.0, 42);
    let cad = cad_from_world(cell_scene().mesh_in_world(), &truth);
    let params = CadParams {
        dense: true,
        ..CadParams::default()
    };
    let calib = calibrate_to_cad(&cad, scan(), CadStart::Init(Iso3::identity()), &params).unwrap();
    let (t, r) = error(&calib.scan_from_cad, &truth);
    let dense = calib.summary.dense.as_ref().expect("a dense summary");
    eprintln!("dense: {:.4} mm {:.5}°, {dense:?}", t * 1e3, r);
    assert!(t < 0.0002 && r < 0.02, "{t} m, {r}°");
    assert!(dense.inliers > 1000 && dense.rmse_m < 0.002, "{dense:?}");
    // The dense stage starts from the corners' answer and only polishes it.
    assert!(dense.moved_m < 0.001, "{dense:?}");
}

#[test]
fn a_cad_drawn_at_the_wrong_scale_is_found_with_scale() {
    let truth = displacement(0.03, 2.0, 43);
    let drawn_scale = 1.004; // the CAD is 0.4 % too large
    let mut cad = cad_from_world(cell_scene().mesh_in_world(), &truth);
    for v in &mut cad.vertices {
        *v = (v.coords * drawn_scale as f32).into();
    }
    let mut params = CadParams::default();
    params.pairs.with_scale = true;
    let calib = calibrate_to_cad(&cad, scan(), CadStart::Init(Iso3::identity()), &params).unwrap();
    let (t, r) = error(&calib.scan_from_cad, &truth);
    eprintln!(
        "scale: {:.6} (truth {:.6}), {:.4} mm {:.5}°",
        calib.scale,
        1.0 / drawn_scale,
        t * 1e3,
        r
    );
    assert!(
        (calib.scale * drawn_scale - 1.0).abs() < 1e-4,
        "{}",
        calib.scale
    );
    assert!(t < 0.0005 && r < 0.02, "{t} m, {r}°");
    // Without the scale the same CAD cannot fit to the noise: the rigid answer is worse.
    let rigid = calibrate_to_cad(
        &cad,
        scan(),
        CadStart::Init(Iso3::identity()),
        &CadParams::default(),
    );
    if let Ok(rigid) = rigid {
        assert!(rigid.summary.after.mean_m > 2.0 * calib.summary.after.mean_m);
    }
}

#[test]
fn the_global_start_needs_no_guess() {
    let truth = displacement(0.4, 40.0, 44);
    let cad = cad_from_world(cell_scene().mesh_in_world(), &truth);
    let calib = calibrate_to_cad(&cad, scan(), CadStart::Global, &CadParams::default()).unwrap();
    let (t, r) = error(&calib.scan_from_cad, &truth);
    eprintln!(
        "global: {:.4} mm {:.5}°, {:?}",
        t * 1e3,
        r,
        calib.summary.global
    );
    assert!(calib.summary.global.is_some());
    assert!(t < 0.0002 && r < 0.02, "{t} m, {r}°");
}
