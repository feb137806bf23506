//! Partly overlapping views of a cell (the simulated door cell, eye-in-hand, a robot 1° / 5 mm off):
//! cellscan ICP from a good start must not be dragged away by its wide coarsest bound.

use cellscan_filter::{VoxelAnchor, VoxelDownsampleParams, voxel_downsample};
use cellscan_geom::pose_difference;
use cellscan_register::{AlignParams, align};
use cellscan_sim::{Mount, PoseNoise, ViewPlan, builtin, simulate_views};

#[test]
fn a_good_start_on_partly_overlapping_views_stays_good() {
    let mut sim = builtin("door_cell").unwrap();
    sim.camera.intrinsics = sim.camera.intrinsics.scaled(212, 120);
    sim.arm.error = PoseNoise {
        rotation_deg: 1.0,
        translation_mm: 5.0,
    };
    sim.plan = ViewPlan::Hemisphere {
        count: 8,
        radius_m: 0.35,
        min_elevation_deg: 50.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    let set = simulate_views(&sim, 7).unwrap();
    let Mount::EyeInHand { flange_from_camera } = set.mount else {
        panic!("eye-in-hand expected")
    };
    let vox = VoxelDownsampleParams {
        voxel_size_m: 0.003,
        anchor: VoxelAnchor::FrameOrigin,
    };
    // Pairs that the wide bound alone dragged 5.6°, 30° and 31° away (measured before the guard).
    for (i, j) in [(0, 1), (0, 2), (0, 5)] {
        let (vi, vj) = (&set.views[i], &set.views[j]);
        let start = |v: &cellscan_sim::View| {
            set.world_from_base * v.base_from_flange_reported * flange_from_camera
        };
        let init = start(vi).inverse() * start(vj);
        let truth = vi.world_from_camera.inverse() * vj.world_from_camera;
        let target = voxel_downsample(&vi.cloud_in_camera, &vox).unwrap();
        let source = voxel_downsample(&vj.cloud_in_camera, &vox).unwrap();
        let r = align(&target, &source, init, &AlignParams::default()).unwrap();
        let before = pose_difference(&init, &truth);
        let after = pose_difference(&r.target_from_source, &truth);
        eprintln!(
            "{i}-{j}: start {:.2} deg {:.1} mm -> {:.3} deg {:.2} mm, fitness {:.2}",
            before.rotation_rad.to_degrees(),
            before.translation_m * 1e3,
            after.rotation_rad.to_degrees(),
            after.translation_m * 1e3,
            r.fitness
        );
        assert!(
            after.rotation_rad.to_degrees() < 0.5 && after.translation_m < 0.003,
            "{i}-{j}: {after:?}"
        );
    }
}
