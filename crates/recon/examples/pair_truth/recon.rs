//! The whole reconstruction on the simulated views with the harness's cellscan ICP settings.

use crate::{Opts, Res};
use cellscan_cloud::PointCloud;
use cellscan_geom::{Iso3, Vec3, pose_difference, worst_relative_difference};
use cellscan_recon::ReconParams;
use std::time::Instant;

/// SplitMix64 with Box-Muller normals (the generator of the recon tests, for the same starts).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
    fn unit(&mut self) -> Vec3 {
        Vec3::new(self.normal(), self.normal(), self.normal()).normalize()
    }
}

/// The worst relative pose (deg, mm) of `poses` against `truth`.
fn worst(poses: &[Iso3], truth: &[Iso3]) -> (f64, f64) {
    let d = worst_relative_difference(poses, truth);
    (d.rotation_rad.to_degrees(), d.translation_m * 1e3)
}

/// The whole reconstruction with these cellscan ICP settings: the 8-view accuracy test's set-up
/// (212 x 120 views, starts up to 3 deg / 10 mm off, noise seed `SEED`), or with the bench's views
/// (`--recon` without `--small`: 10 views of 100k points, starts 2 deg / 5 mm off).
pub(crate) fn recon(o: &Opts) -> Res<()> {
    let simulated = crate::simulate(o, o.noise)?;
    let truth: Vec<Iso3> = simulated
        .views
        .iter()
        .map(|v| v.world_from_camera)
        .collect();
    let mut rng = Rng::new(5);
    let starts: Vec<Iso3> = truth
        .iter()
        .enumerate()
        .map(|(k, t)| {
            if o.small || o.full.is_some() {
                let (r, d) = (3.0 * rng.uniform().sqrt(), 0.01 * rng.uniform().sqrt());
                let (axis, along) = (rng.unit(), rng.unit());
                t * Iso3::new(along * d, axis * r.to_radians())
            } else {
                let a = (k as f64) * 2.4;
                let dir = Vec3::new(a.cos(), a.sin(), 0.5).normalize();
                t * Iso3::new(
                    dir.cross(&Vec3::z()).normalize() * 0.005,
                    dir * 2f64.to_radians(),
                )
            }
        })
        .collect();
    let views = simulated
        .views
        .iter()
        .zip(&starts)
        .enumerate()
        .map(|(k, (v, s))| {
            let c = &v.cloud_in_camera;
            let c = if o.small || o.full.is_some() {
                c.clone()
            } else {
                PointCloud::from_positions(
                    (0..100_000)
                        .map(|i| c.positions[i * c.len() / 100_000])
                        .collect(),
                )
            };
            (format!("v{k}"), c, *s)
        })
        .collect();
    let mut set = cellscan_recon::ViewSet::from_clouds(views);
    set.preprocess.ray_plane_k = o.ray_k;
    let mut params = ReconParams::default();
    if let Some(v) = o.full {
        params.voxel_m = v;
    } else if !o.small {
        set.preprocess.voxel_m = Some(0.0008);
        params.fusion.voxel_m = Some(0.002);
    }
    params.pairs.align.cellscan = o.params.clone();
    let t = Instant::now();
    let result = cellscan_recon::reconstruct(&set, &params)?;
    let poses: Vec<Iso3> = result.views.iter().map(|v| v.world_from_camera).collect();
    let w = worst(&poses, &truth);
    if std::env::var_os("PAIR_TRUTH_EDGES").is_some() {
        for e in &result.edges {
            let gt = truth[e.i].inverse() * truth[e.j];
            let d = pose_difference(&e.i_from_j, &gt);
            let g = pose_difference(&(poses[e.i].inverse() * poses[e.j]), &gt);
            println!(
                "edge {}-{} {:?} fit {:.2} edge err {:.4} deg {:.3} mm | graph {:.4} deg {:.3} mm",
                e.i,
                e.j,
                e.status,
                e.fitness,
                d.rotation_rad.to_degrees(),
                d.translation_m * 1e3,
                g.rotation_rad.to_degrees(),
                g.translation_m * 1e3
            );
        }
    }
    println!(
        "recon seed {}: worst relative pose {:.4} deg / {:.3} mm, {:.1} s (pairwise {:.1} s, {} registrations)",
        o.seed,
        w.0,
        w.1,
        t.elapsed().as_secs_f64(),
        result.timing.pairwise_s,
        result.timing.registrations
    );
    Ok(())
}
