//! Target-free hand-eye calibration on the simulator's door cell: depth views of the door panel (and
//! the cell around it) from a hemisphere of robot poses, the true `flange_from_camera` known.

use cellscan_calib::{CalibError, ScanParams, calibrate_from_scans};
use cellscan_geom::{Iso3, Vec3, pose_difference};
use cellscan_recon::{Preprocess, Rig, ViewSet, ViewSource, ViewSpec};
use cellscan_sim::{Mount, PoseNoise, ViewPlan, builtin, simulate_views};

/// The door cell with `count` views at `width`x`height` pixels and the given robot-pose error.
fn door_views(count: usize, width: u32, height: u32, robot: PoseNoise) -> cellscan_sim::ViewSet {
    let mut sim = builtin("door_cell").unwrap();
    sim.camera.intrinsics = sim.camera.intrinsics.scaled(width, height);
    sim.arm.error = robot;
    sim.plan = ViewPlan::Hemisphere {
        count,
        radius_m: 0.35,
        min_elevation_deg: 45.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    simulate_views(&sim, 11).unwrap()
}

/// The recon view set of the simulated views, started from `guess` (a wrong `flange_from_camera`).
fn view_set(sim: &cellscan_sim::ViewSet, guess: Iso3) -> ViewSet {
    ViewSet {
        file: None,
        unit: cellscan_geom::LengthUnit::Metre,
        rig: Rig::EyeInHand {
            flange_from_camera: guess,
            world_from_base: Iso3::identity(),
        },
        views: sim
            .views
            .iter()
            .enumerate()
            .map(|(k, v)| ViewSpec {
                name: format!("v{k}"),
                source: ViewSource::Cloud(v.cloud_in_camera.clone()),
                world_from_camera: v.base_from_flange_reported * guess,
                base_from_flange: Some(v.base_from_flange_reported),
            })
            .collect(),
        preprocess: Preprocess::default(),
    }
}

fn flange_from_camera(sim: &cellscan_sim::ViewSet) -> Iso3 {
    match sim.mount {
        Mount::EyeInHand { flange_from_camera } => flange_from_camera,
        Mount::EyeToHand { .. } => panic!("the door cell is eye-in-hand"),
    }
}

#[test]
fn door_cell_scans_recover_the_hand_eye_transform() {
    let sim = door_views(
        8,
        212,
        120,
        PoseNoise {
            rotation_deg: 0.0,
            translation_mm: 0.0,
        },
    );
    let truth = flange_from_camera(&sim);
    // A mounting drawing 2 degrees and 10 mm off.
    let guess = truth
        * Iso3::new(
            Vec3::new(0.006, -0.005, 0.006),
            Vec3::new(0.02, -0.015, 0.02),
        );
    let start = pose_difference(&guess, &truth);
    let params = ScanParams {
        voxel_m: 0.005,
        ..ScanParams::default()
    };
    let report = calibrate_from_scans(&view_set(&sim, guess), &params).unwrap();
    let ax_xb = pose_difference(&report.from_motions.hand_eye.camera_transform(), &truth);
    let joint = pose_difference(&report.hand_eye.camera_transform(), &truth);
    let j = report.joint.as_ref().unwrap();
    eprintln!(
        "scans: start {:.3} deg {:.2} mm; AX=XB {:.3} deg {:.2} mm; joint {:.4} deg {:.3} mm \
         ({} views used, {} pairs, rmse {:.3} -> {:.3} mm, {} iterations, converged {}, points {:?})",
        start.rotation_rad.to_degrees(),
        start.translation_m * 1e3,
        ax_xb.rotation_rad.to_degrees(),
        ax_xb.translation_m * 1e3,
        joint.rotation_rad.to_degrees(),
        joint.translation_m * 1e3,
        report.used.len(),
        j.pairs.len(),
        j.initial_rmse_m * 1e3,
        j.final_rmse_m * 1e3,
        j.iterations,
        j.converged,
        report.points
    );
    assert!(report.used.len() >= 7, "{:?}", report.used);
    assert!(
        joint.rotation_rad.to_degrees() < 0.2 && joint.translation_m < 0.001,
        "joint refinement: {joint:?}"
    );
    // The refinement minimises a robust cost (a kernel at a multiple of the MAD), not the RMSE of
    // every match within the bound: that may move either way in its last digits (1.0650 -> 1.0653
    // mm here), a growth beyond 0.1 % would be a worse fit.
    assert!(j.final_rmse_m <= j.initial_rmse_m * 1.001, "{j:?}");
}

#[test]
fn scans_without_flange_poses_are_refused_naming_the_view() {
    let sim = door_views(
        3,
        106,
        60,
        PoseNoise {
            rotation_deg: 0.0,
            translation_mm: 0.0,
        },
    );
    let mut set = view_set(&sim, flange_from_camera(&sim));
    set.views[1].base_from_flange = None;
    let e = calibrate_from_scans(&set, &ScanParams::default()).unwrap_err();
    assert!(matches!(e, CalibError::Scans { .. }), "{e}");
    assert!(e.to_string().contains("views[1] (v1)"), "{e}");
}
