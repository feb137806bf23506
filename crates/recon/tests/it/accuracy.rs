//! Accuracy against the simulator's truth: 8 views around the door panel with starting poses off by
//! up to 3° and 10 mm (eye-in-hand), and the eye-to-hand cell end to end through its rig.

use crate::reconstruct::{door_sim, relative_errors};
use crate::rng::Rng;
use cellscan_geom::{Iso3, Vec3, pose_difference};
use cellscan_recon::{EdgeStatus, ReconParams, Rig, ViewSet, reconstruct};
use cellscan_sim::{Mount, PoseNoise, ViewPlan, builtin, simulate_views};

/// A rigid motion of exactly `rotation_deg` and `translation_m`, about and along random directions.
fn offset(rng: &mut Rng, rotation_deg: f64, translation_m: f64) -> Iso3 {
    let mut unit = || {
        let v = Vec3::new(rng.normal(), rng.normal(), rng.normal());
        v / v.norm()
    };
    let (axis, along) = (unit(), unit());
    Iso3::new(along * translation_m, axis * rotation_deg.to_radians())
}

#[test]
fn eight_views_started_3_deg_and_10_mm_off_recover_their_relative_poses() {
    // The D435i's own 848x480 depth stream (at 212x120 a pixel is 2.3 mm wide on the part).
    let mut sim = door_sim(8, 0.0, 0.0);
    sim.camera.intrinsics = builtin("door_cell").unwrap().camera.intrinsics;
    let simulated = simulate_views(&sim, 11).unwrap();
    let truth: Vec<Iso3> = simulated
        .views
        .iter()
        .map(|v| v.world_from_camera)
        .collect();
    let mut rng = Rng::new(5);
    let starts: Vec<Iso3> = truth
        .iter()
        .map(|t| {
            // Uniform over the ball of 3° and of 10 mm (radius ∝ √u for the disc-like spread).
            let (r, d) = (3.0 * rng.uniform().sqrt(), 0.01 * rng.uniform().sqrt());
            t * offset(&mut rng, r, d)
        })
        .collect();
    let views = simulated
        .views
        .iter()
        .zip(&starts)
        .enumerate()
        .map(|(k, (v, s))| (format!("v{k}"), v.cloud_in_camera.clone(), *s))
        .collect();
    let set = ViewSet::from_clouds(views);
    let result = reconstruct(&set, &ReconParams::default()).unwrap();
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let (before, after) = (
        relative_errors(&starts, &truth),
        relative_errors(&poses, &truth),
    );
    let pruned = result
        .edges
        .iter()
        .filter(|e| e.status != EdgeStatus::Kept)
        .count();
    eprintln!(
        "8 views, worst relative pose: start {:.3} deg / {:.2} mm -> {:.4} deg / {:.3} mm ({pruned} of {} edges not kept; {:?})",
        before.0,
        before.1,
        after.0,
        after.1,
        result.edges.len(),
        result.timing
    );
    // Measured (seed 11/5, 848x480 views, 3 mm voxel): 4.96° / 24.6 mm -> 0.031° / 0.16 mm; noise
    // seeds 12, 13, 14: 0.048 / 0.27, 0.028 / 0.21, 0.024 / 0.23 (translations at the cameras,
    // 0.35 m from the part); seeds 15-18, not used to choose the filter's 49 neighbours:
    // 0.037-0.046° / 0.18-0.25 mm. Without the ray-plane filter (`Preprocess::ray_plane_k`, the views'
    // depth noise is 2.7 mm at their median range, as much as the voxel): 0.074 / 0.24, 0.051 /
    // 0.35, 0.028 / 0.29, 0.059 / 0.42. Without the relative depth limit
    // (`Preprocess::max_depth_ratio`) the floor 1.3-2.4 m away steered the pairs: 0.24 / 1.17,
    // 1.10 / 5.91, 0.35 / 2.04, 0.27 / 1.47.
    assert!(after.0 < 0.1 && after.1 < 0.3, "{after:?}");
    assert!(after.0 < before.0 / 20.0 && after.1 < before.1 / 20.0);
}

#[test]
fn eye_to_hand_views_through_the_rig_end_closer_to_the_truth() {
    let mut sim = builtin("door_eye_to_hand").unwrap();
    sim.camera.intrinsics = sim.camera.intrinsics.scaled(212, 120);
    sim.arm.error = PoseNoise {
        rotation_deg: 1.0,
        translation_mm: 5.0,
    };
    if let ViewPlan::Hemisphere { count, .. } = &mut sim.plan {
        *count = 6;
    }
    let simulated = simulate_views(&sim, 3).unwrap();
    let Mount::EyeToHand { .. } = simulated.mount else {
        panic!("eye-to-hand expected")
    };
    let base_from_camera = simulated.hand_eye();
    let rig = Rig::EyeToHand { base_from_camera };
    // The world is the flange (part) frame: the camera as the part sees it.
    let truth: Vec<Iso3> = simulated
        .views
        .iter()
        .map(|v| v.base_from_flange_true.inverse() * base_from_camera)
        .collect();
    let views = simulated
        .views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let start = rig.world_from_camera(&v.base_from_flange_reported);
            (format!("v{k}"), v.cloud_in_camera.clone(), start)
        })
        .collect();
    let mut set = ViewSet::from_clouds(views);
    set.rig = rig;
    // The fixed background (floor, post) does not move with the part: keep the part's depths only.
    set.preprocess.max_depth_m = 0.7;
    let starts: Vec<Iso3> = set.views.iter().map(|v| v.world_from_camera).collect();
    let result = reconstruct(&set, &ReconParams::default()).unwrap();
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let (before, after) = (
        relative_errors(&starts, &truth),
        relative_errors(&poses, &truth),
    );
    eprintln!(
        "eye-to-hand, 6 views, worst relative pose: robot {:.3} deg / {:.2} mm -> {:.4} deg / {:.3} mm",
        before.0, before.1, after.0, after.1
    );
    assert!(result.views.iter().all(|v| !v.isolated));
    assert!(
        after.0 < before.0 / 3.0 && after.1 < before.1 / 3.0,
        "{after:?}"
    );
    for k in 0..poses.len() {
        let d = pose_difference(&poses[k], &truth[k]);
        assert!(d.rotation_rad.is_finite() && d.translation_m < 0.05);
    }
}
