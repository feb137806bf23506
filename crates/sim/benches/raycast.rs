//! Depth-view and laser-scan throughput. Issue 5's targets: a D435i view (848x480) of a
//! ~100k-triangle scene in under 50 ms, 2M scan points in under 2 s.
//!
//! `depth_view` renders the door panel at 1.55 mm cells (97.7k triangles, filling most of the image
//! from 0.3 m) three ways in one run: the z-buffer rasteriser (`raster`), one parry3d-f64 ray per
//! pixel (`ray_cast`, the same image), and the whole camera (`render`: raster + noise model).
//!
//! Measured 2026-12-13 on the 2-core dev machine, idle (load average 1.5-1.7): raster 13.6 ms,
//! ray cast 66.9 ms (4.9x the raster), render 20.1 ms (raster + noise: the whole view, under the
//! 50 ms target), scene build 80.5 ms; the 2.24 M-ray laser scan 275 ms (2 s target). Under load
//! 18-20 (eight parallel builds) the same benches gave raster 66-88 ms, render 142 ms, laser 1.64 s.
#![allow(missing_docs)] // criterion_group! generates undocumented public items.

use cellscan_geom::Iso3;
use cellscan_geom::Point3;
use cellscan_sim::{
    DepthCamera, LaserScanner, RayScene, Role, Scene, SceneObject, Shape, builtin, look_at_z_up,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn depth_view(c: &mut Criterion) {
    let panel = SceneObject::new(
        "door",
        Role::Part,
        &Shape::Panel { cell_m: 0.00155 },
        Iso3::identity(),
    )
    .unwrap();
    let scene = Scene {
        name: "panel".into(),
        objects: vec![panel],
    };
    let rays = RayScene::new(&scene);
    let camera = DepthCamera::default();
    let k = camera.intrinsics;
    let world_from_camera = look_at_z_up(&Point3::new(0.05, -0.1, 0.3), &Point3::origin()).unwrap();
    let mut g = c.benchmark_group("depth_view_848x480_panel_98k_triangles");
    g.sample_size(10);
    g.throughput(Throughput::Elements(848 * 480));
    g.bench_function("raster", |b| {
        b.iter(|| rays.depth_image(&k, &world_from_camera, 4.5))
    });
    g.bench_function("ray_cast", |b| {
        b.iter(|| rays.depth_image_ray_cast(&k, &world_from_camera, 4.5))
    });
    g.bench_function("render", |b| {
        b.iter(|| camera.render(&rays, &world_from_camera, 1))
    });
    g.bench_function("build_scene", |b| b.iter(|| RayScene::new(&scene)));
    g.finish();
}

fn laser_scan(c: &mut Criterion) {
    let sim = builtin("door_cell").unwrap();
    let rays = RayScene::new(&sim.scene);
    // 0.15° x 0.15° over a full turn and -60° to +80°: 2.24 M rays.
    let scanner = LaserScanner {
        azimuth_step_deg: 0.15,
        elevation_step_deg: 0.15,
        ..sim.scanner
    };
    let (n_az, n_el) = scanner.grid();
    let mut g = c.benchmark_group("laser_scan");
    g.sample_size(10);
    g.throughput(Throughput::Elements((n_az * n_el) as u64));
    g.bench_function("door_cell_station_0", |b| {
        b.iter(|| scanner.scan(&rays, &sim.stations[0], 1))
    });
    g.finish();
}

criterion_group!(benches, depth_view, laser_scan);
criterion_main!(benches);
