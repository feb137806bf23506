//! Reconstruction against the simulator's ground truth: the door cell seen by an eye-in-hand D435i
//! from 6 poses the robot reports with 1° / 5 mm error (standard deviations).

use cellscan_cloud::{KdTree, PointCloud, SpatialIndex};
use cellscan_geom::{Iso3, pose_difference, worst_relative_difference};
use cellscan_recon::{EdgeStatus, ReconParams, ViewSet, reconstruct};
use cellscan_sim::{Mount, PoseNoise, Simulation, ViewPlan, builtin, simulate_views};

/// The door cell at a low resolution (fast), with a noisy robot.
pub fn door_sim(count: usize, rotation_deg: f64, translation_mm: f64) -> Simulation {
    let mut sim = builtin("door_cell").unwrap();
    sim.camera.intrinsics = sim.camera.intrinsics.scaled(212, 120);
    sim.arm.error = PoseNoise {
        rotation_deg,
        translation_mm,
    };
    sim.plan = ViewPlan::Hemisphere {
        count,
        radius_m: 0.35,
        min_elevation_deg: 50.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    sim
}

/// The views with starting poses from the reported flange poses and the true hand-eye.
pub fn view_set(set: &cellscan_sim::ViewSet) -> (ViewSet, Vec<Iso3>) {
    let Mount::EyeInHand { flange_from_camera } = set.mount else {
        panic!("eye-in-hand expected")
    };
    let views = set
        .views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let start = set.world_from_base * v.base_from_flange_reported * flange_from_camera;
            (format!("v{k}"), v.cloud_in_camera.clone(), start)
        })
        .collect();
    let truth = set.views.iter().map(|v| v.world_from_camera).collect();
    (ViewSet::from_clouds(views), truth)
}

/// Largest error over all pairs of the relative poses `T_i⁻¹ T_j`: (degrees, mm).
pub fn relative_errors(poses: &[Iso3], truth: &[Iso3]) -> (f64, f64) {
    let d = worst_relative_difference(poses, truth);
    (d.rotation_rad.to_degrees(), d.translation_m * 1e3)
}

/// Median point-to-plane distance (mm) from `model` to the true surface sampled by `truth` (with
/// true normals), after moving the model by `truth_from_model`.
fn median_surface_distance_mm(
    model: &PointCloud,
    truth: &PointCloud,
    truth_from_model: &Iso3,
) -> f64 {
    let tree = KdTree::build(&truth.positions).unwrap();
    let normals = truth.normals.as_ref().unwrap();
    let moved = model.transformed(truth_from_model);
    let mut d: Vec<f64> = moved
        .positions
        .iter()
        .filter_map(|p| {
            let nb = tree.nearest_within(p, 0.01)?;
            let q = truth.positions[nb.index as usize];
            Some(f64::from(normals[nb.index as usize].dot(&(p - q))).abs() * 1e3)
        })
        .collect();
    assert!(
        d.len() > moved.len() / 2,
        "most of the model is near the truth"
    );
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

#[test]
fn door_cell_views_end_closer_to_the_truth_than_the_robot_put_them() {
    let sim = door_sim(6, 1.0, 5.0);
    let simulated = simulate_views(&sim, 7).unwrap();
    let (set, truth) = view_set(&simulated);
    let starts: Vec<Iso3> = set.views.iter().map(|v| v.world_from_camera).collect();
    let result = reconstruct(&set, &ReconParams::default()).unwrap();
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let before = relative_errors(&starts, &truth);
    let after = relative_errors(&poses, &truth);
    let kept = result
        .edges
        .iter()
        .filter(|e| e.status == EdgeStatus::Kept)
        .count();
    eprintln!(
        "relative poses, worst pair: robot {:.3} deg / {:.2} mm, reconstruction {:.4} deg / {:.3} mm; {kept} of {} edges kept; {:?}",
        before.0,
        before.1,
        after.0,
        after.1,
        result.edges.len(),
        result.timing
    );
    for e in &result.edges {
        let d = pose_difference(&e.i_from_j, &(truth[e.i].inverse() * truth[e.j]));
        eprintln!(
            "edge {}-{}: overlap {:.2} fitness {:.2} rmse {:.2} mm, error {:.3} deg {:.2} mm, {:?}",
            e.i,
            e.j,
            e.overlap,
            e.fitness,
            e.rmse_m * 1e3,
            d.rotation_rad.to_degrees(),
            d.translation_m * 1e3,
            e.status
        );
    }
    // Measured (seed 7, 6 views of 212x120 pixels): 2.4 deg / 9 mm before, about 0.2 deg / 1.3 mm after;
    // the 0.1 deg / 0.3 mm needs full-resolution views (see the crate README).
    assert!(after.0 < 0.5 && after.1 < 2.5, "after: {after:?}");
    assert!(after.0 < before.0 / 5.0 && after.1 < before.1 / 5.0);
    // Each view relative to the first, before and after.
    for k in 1..poses.len() {
        let rel = |p: &[Iso3]| {
            pose_difference(&(p[0].inverse() * p[k]), &(truth[0].inverse() * truth[k]))
        };
        let (b, a) = (rel(&starts), rel(&poses));
        eprintln!(
            "view {k}: robot {:.3} deg {:.2} mm -> {:.4} deg {:.3} mm",
            b.rotation_rad.to_degrees(),
            b.translation_m * 1e3,
            a.rotation_rad.to_degrees(),
            a.translation_m * 1e3
        );
        // The displacement an error makes at the part, 0.35 m in front of the camera.
        let at_part = |d: cellscan_geom::PoseDifference| d.translation_m + 0.35 * d.rotation_rad;
        assert!(at_part(a) < at_part(b), "view {k}");
    }
    assert!(result.views.iter().all(|v| !v.isolated && v.fitness > 0.5));
    // The model against the true surface, in the frame of the first view's truth.
    let mut truth_cloud = PointCloud::default();
    for v in &simulated.views {
        truth_cloud.concatenate(&v.cloud_in_camera.transformed(&v.world_from_camera));
    }
    let truth_from_model = truth[0] * poses[0].inverse();
    let median = median_surface_distance_mm(&result.model, &truth_cloud, &truth_from_model);
    eprintln!(
        "model: {} points, median distance to the true surface {median:.3} mm",
        result.model.len()
    );
    assert!(median < 1.0, "{median} mm");
}
