//! Pairs of simulated door-cell views registered from their TRUE relative pose, as
//! `cellscan reconstruct` registers them (its preprocessing, its pyramids, its cellscan ICP settings):
//! per pair the error to the truth against what the result's own information says it should be.
//!
//! ```sh
//! cargo run --release -p cellscan-recon --example pair_truth -- [SEED] [options]
//! ```
//!
//! The views are the `multiview` bench's (10 views of the door cell on a 0.35 m hemisphere, thinned
//! to 100k points, preprocessed at 0.8 mm), or with `--small` the 8-view test's (212 x 120 pixels,
//! preprocessed at 3 mm), or with `--full V` 8 views at 848 x 480, all points, preprocessed at
//! V m (the finest level's noise and growth, the denoise gate's inputs, go to stderr). Options
//! switch one thing at a time:
//! `--clean-source` (the source views without noise), `--no-noise` (no view noise), `--no-quant`,
//! `--no-dropout`, `--ray K` (the ray-plane filter's neighbours, 0 for off; default the recon default),
//! `--pairs N` (how many pairs, spread over the overlap ranking; default 10),
//! `--max-growth X` (the denoise gate's growth bound, default 1.5),
//! `--fine-only` (only the finest stage, bounded at its 3 voxels), `--tol X` (finest step tolerance,
//! voxels), `--iters N`, `--knn K` (finest normals), `--no-border`, `--no-kernel`,
//! `--residual sym|frozen|plane|gicp`, `--voxel M`, `--no-denoise` (the finest stage on the views
//! as they are; recon's default projects both onto their local planes when both are noisy),
//! `--denoise` (that projection, recon's default), `--project-target` (the target only),
//! `--true-normals` (each point takes the normal of the noise-free view), `--offset DEG` (start off
//! the truth by DEG about a fixed axis, and DEG x 2 mm). `--probe` prints each pair's stickiness
//! (how much weaker the re-associated restoring force is than the fixed-pair model); `--recon`
//! runs the whole reconstruction (the 8-view test's set-up with `--small`, else the bench's).
//!
//! Columns: rotation and translation error to the truth; `sig` the inverse-information standard
//! deviations of the result (`σ_r² H⁻¹`, `σ_r` the finest residual's RMS), worst direction; `chi`
//! the error's length in those sigmas (`√(δᵀ H δ) / σ_r`); iterations; time. On stderr the same
//! error in the sigmas of point-to-plane's `H` and of the sandwich `σ_r² K⁻¹ H K⁻¹` (`K` the
//! re-associated stiffness).

use cellscan_cloud::{Attributes, PointCloud};
use cellscan_geom::{Iso3, Mat6, Vec3, Vec6, pose_difference, se3_log};
use cellscan_recon::{PairParams, Preprocess, ReconParams, find_overlaps, preprocess_view};
use cellscan_register::{
    CellscanParams, Denoised, FineResidual, Pyramid, PyramidParams, align_cellscan_pyramids,
    median_spacing_m,
};
use cellscan_sim::{DepthNoise, PoseNoise, ViewPlan, builtin, simulate_views};
use rayon::prelude::*;
use std::time::Instant;

mod probes;
mod recon;

use probes::{residual_rms, stickiness, stiffness, true_normals};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Command-line switches.
struct Opts {
    seed: u64,
    small: bool,
    full: Option<f64>,
    clean_source: bool,
    true_normals: bool,
    probe: bool,
    recon: bool,
    project_target: bool,
    noise: DepthNoise,
    pairs: usize,
    fine_only: bool,
    offset_deg: f64,
    ray_k: Option<usize>,
    params: CellscanParams,
}

fn opts() -> Res<Opts> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut o = Opts {
        seed: 1,
        small: false,
        full: None,
        clean_source: false,
        true_normals: false,
        probe: false,
        recon: false,
        project_target: false,
        noise: DepthNoise::default(),
        pairs: 10,
        fine_only: false,
        offset_deg: 0.0,
        ray_k: Preprocess::default().ray_plane_k,
        params: ReconParams::default().pairs.align.cellscan,
    };
    let mut it = args.iter();
    let value = |it: &mut std::slice::Iter<'_, String>, name: &str| -> Res<f64> {
        Ok(it.next().ok_or(format!("{name} needs a value"))?.parse()?)
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--small" => o.small = true,
            "--full" => o.full = Some(value(&mut it, a)?),
            "--clean-source" => o.clean_source = true,
            "--true-normals" => o.true_normals = true,
            "--probe" => o.probe = true,
            "--recon" => o.recon = true,
            "--project-target" => o.project_target = true,
            "--no-noise" => o.noise.rms_per_m = 0.0,
            "--no-quant" => o.noise.depth_unit_m = 0.0,
            "--no-dropout" => {
                o.noise.dropout = 0.0;
                o.noise.edge_jump = 0.0;
                o.noise.grazing_limit_deg = 90.0;
            }
            "--pairs" => o.pairs = value(&mut it, a)? as usize,
            "--fine-only" => o.fine_only = true,
            "--tol" => o.params.fine_tolerance = value(&mut it, a)?,
            "--iters" => o.params.max_iterations = value(&mut it, a)? as u32,
            "--knn" => o.params.prepare.finest_knn = Some(value(&mut it, a)? as usize),
            "--no-border" => o.params.border_ratio = None,
            "--no-kernel" => o.params.fine_kernel_kappa = None,
            "--voxel" => o.params.voxel_m = Some(value(&mut it, a)?),
            "--offset" => o.offset_deg = value(&mut it, a)?,
            "--ray" => o.ray_k = Some(value(&mut it, a)? as usize).filter(|&k| k > 0),
            "--max-growth" => o.params.denoise_max_growth = value(&mut it, a)?,
            "--no-denoise" => {
                o.params.denoise_min_noise = None;
                o.params.prepare.denoise_finest = false;
            }
            "--denoise" => {
                o.params.denoise_min_noise = Some(0.1);
                o.params.prepare.denoise_finest = true;
            }
            "--residual" => {
                o.params.fine_residual = match it.next().map(String::as_str) {
                    Some("sym") => FineResidual::Symmetric,
                    Some("frozen") => FineResidual::FrozenSymmetric,
                    Some("plane") => FineResidual::PointToPlane,
                    Some("gicp") => FineResidual::Gicp,
                    other => return Err(format!("--residual {other:?}").into()),
                }
            }
            s => match s.parse() {
                Ok(seed) => o.seed = seed,
                Err(_) => return Err(format!("unknown argument {s}").into()),
            },
        }
    }
    Ok(o)
}

/// The simulated door-cell views: the 8-view accuracy test's (212 x 120) with `--small`, else the
/// bench's 10, with `noise`, at noise seed `o.seed`.
pub(crate) fn simulate(o: &Opts, noise: DepthNoise) -> Res<cellscan_sim::ViewSet> {
    let mut sim = builtin("door_cell")?;
    sim.arm.error = PoseNoise::default();
    sim.camera.noise = noise;
    if o.small {
        sim.camera.intrinsics = sim.camera.intrinsics.scaled(212, 120);
    } else if o.full.is_some() {
        sim.camera.intrinsics = sim.camera.intrinsics.scaled(848, 480);
    }
    sim.plan = ViewPlan::Hemisphere {
        count: if o.small || o.full.is_some() { 8 } else { 10 },
        radius_m: 0.35,
        min_elevation_deg: 50.0,
        max_elevation_deg: 80.0,
        target_m: None,
    };
    Ok(simulate_views(&sim, o.seed)?)
}

/// The views in their camera frames (preprocessed as `reconstruct` does) and their true poses.
fn views(o: &Opts, noise: DepthNoise) -> Res<(Vec<PointCloud>, Vec<Iso3>)> {
    let simulated = simulate(o, noise)?;
    let truth = simulated
        .views
        .iter()
        .map(|v| v.world_from_camera)
        .collect();
    let mut pre = Preprocess {
        ray_plane_k: o.ray_k,
        ..Preprocess::default()
    };
    if let Some(v) = o.full {
        pre.voxel_m = Some(v);
    } else if !o.small {
        pre.voxel_m = Some(0.0008);
    }
    let clouds = simulated
        .views
        .par_iter()
        .map(|v| {
            let c = &v.cloud_in_camera;
            let c = if o.small || o.full.is_some() {
                c.clone()
            } else {
                let n = c.len().min(100_000);
                PointCloud::from_positions((0..n).map(|i| c.positions[i * c.len() / n]).collect())
            };
            preprocess_view(&c, &pre, Some(0.003), "view").map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((clouds, truth))
}

/// The pyramids `cellscan reconstruct` builds (the views' median spacing as the finest voxel).
fn pyramids(clouds: &[PointCloud], c: &CellscanParams) -> Res<(Vec<Pyramid>, f64)> {
    let v = match c.voxel_m {
        Some(v) => v,
        None => {
            let mut s: Vec<f64> = clouds
                .iter()
                .filter_map(|cl| {
                    let tree = cellscan_cloud::KdTree::build(&cl.positions).ok()?;
                    median_spacing_m(cl, &tree)
                })
                .collect();
            s.sort_by(f64::total_cmp);
            s[s.len() / 2]
        }
    };
    let p = PyramidParams {
        voxels_m: c.voxels_m(v),
        needs: Attributes {
            normals: true,
            covariances: c.fine_residual == FineResidual::Gicp,
            ..Attributes::default()
        },
        prepare: c.prepare,
    };
    let built = clouds
        .par_iter()
        .map(|cl| Pyramid::build(cl, &p))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((built, v))
}

fn main() -> Res<()> {
    let o = opts()?;
    if o.recon {
        return recon::recon(&o);
    }
    let (clouds, truth) = views(&o, o.noise)?;
    let clean = if o.clean_source || o.true_normals {
        Some(views(&o, DepthNoise::none())?.0)
    } else {
        None
    };
    let c = &o.params;
    let (mut pyr, v) = pyramids(&clouds, c)?;
    let clean_pyr = match &clean {
        Some(cl) => Some(pyramids(cl, c)?.0),
        None => None,
    };
    if let (true, Some(cp)) = (o.true_normals, &clean_pyr) {
        for (p, q) in pyr.iter_mut().zip(cp) {
            true_normals(p, q);
        }
    }
    let clean_pyr = clean_pyr.filter(|_| o.clean_source);
    for (k, p) in pyr.iter().enumerate().take(3) {
        if let Some(l) = p.levels.last() {
            let kk = c.prepare.finest_knn.unwrap_or(c.prepare.knn);
            let d = Denoised::new(&l.prepared, kk)?;
            eprintln!(
                "view {k} finest: noise {:.3} mm ({:.2} voxels), growth {:.2}",
                d.noise_m * 1e3,
                d.noise_m / v,
                d.growth
            );
        }
    }
    // Each view as a target with its finest level projected onto its local planes.
    let projected: Vec<Pyramid> = pyr
        .iter()
        .map(|p| {
            let mut p = p.clone();
            if o.project_target
                && let Some(l) = p.levels.last_mut()
            {
                let k = c.prepare.finest_knn.unwrap_or(c.prepare.knn);
                if let Ok(d) = Denoised::new(&l.prepared, k) {
                    *l = cellscan_register::Level::new(l.voxel_m, d.prepared, None);
                }
            }
            p
        })
        .collect();
    let in_world: Vec<PointCloud> = clouds
        .iter()
        .zip(&truth)
        .map(|(c, t)| c.transformed(t))
        .collect();
    let mut overlaps = find_overlaps(&in_world, &PairParams::default());
    overlaps.sort_by(|a, b| b.2.total_cmp(&a.2));
    let step = (overlaps.len() / o.pairs.max(1)).max(1);
    let chosen: Vec<_> = overlaps
        .iter()
        .step_by(step)
        .take(o.pairs)
        .copied()
        .collect();
    println!(
        "seed {} {} views, finest voxel {:.2} mm, {} points/view (finest level ~{}), {} of {} pairs",
        o.seed,
        clouds.len(),
        v * 1e3,
        clouds[0].len(),
        pyr[0].levels.last().map_or(0, |l| l.prepared.cloud.len()),
        chosen.len(),
        overlaps.len()
    );
    println!("pair   ovl   rot°     mm    sig_rot° sig_mm  chi    it   ms");
    let (mut sr, mut st, mut sms) = (0.0, 0.0, 0.0);
    let mut rots = Vec::new();
    let off = Iso3::new(
        Vec3::new(1.0, -0.5, 0.3).normalize() * 2e-3 * o.offset_deg,
        Vec3::new(0.3, 1.0, -0.4).normalize() * o.offset_deg.to_radians(),
    );
    if o.probe {
        println!(
            "pair  stickiness 1 - (restoring force / fixed-pair stiffness), point-to-plane, +-0.3 mm:"
        );
        println!("      raw (stiff, weak dir) | target projected | both projected");
        for &(i, j, _) in &chosen {
            let gt = truth[i].inverse() * truth[j];
            let (t, s) = (&pyr[i], &pyr[j]);
            let (tl, sl) = (
                t.levels.last().ok_or("no level")?,
                s.levels.last().ok_or("no level")?,
            );
            let k = c.prepare.finest_knn.unwrap_or(c.prepare.knn);
            let (td, sd) = (
                Denoised::new(&tl.prepared, k)?,
                Denoised::new(&sl.prepared, k)?,
            );
            let d = c.dist_factor * v;
            let a = stickiness(&tl.prepared, &sl.prepared, &gt, d);
            let b = stickiness(&td.prepared, &sl.prepared, &gt, d);
            let e = stickiness(&td.prepared, &sd.prepared, &gt, d);
            println!(
                "{i}-{j}  {:.2} {:.2} | {:.2} {:.2} | {:.2} {:.2}",
                a.0, a.1, b.0, b.1, e.0, e.1
            );
        }
        return Ok(());
    }
    for &(i, j, ovl) in &chosen {
        let gt = truth[i].inverse() * truth[j];
        let (t, s) = (&projected[i], clean_pyr.as_ref().map_or(&pyr[j], |p| &p[j]));
        let t0 = Instant::now();
        let r = if o.fine_only {
            let last = |p: &Pyramid| Pyramid {
                levels: p.levels[p.levels.len() - 1..].to_vec(),
            };
            let fine = CellscanParams {
                max_dist_m: Some(c.dist_factor * v),
                ..c.clone()
            };
            align_cellscan_pyramids(&last(t), &last(s), gt * off, &fine)?
        } else {
            align_cellscan_pyramids(t, s, gt * off, c)?
        };
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let d = pose_difference(&r.target_from_source, &gt);
        let delta: Vec6 = se3_log(&(gt.inverse() * r.target_from_source));
        let sigma_r = residual_rms(t, s, &r.target_from_source, c.dist_factor * v);
        let h: Mat6 = (r.information + r.information.transpose()) * 0.5;
        let cov = h.try_inverse().unwrap_or_else(Mat6::zeros) * sigma_r * sigma_r;
        let block = |k: usize| {
            cov.fixed_view::<3, 3>(k, k)
                .into_owned()
                .symmetric_eigenvalues()
                .max()
                .max(0.0)
                .sqrt()
        };
        let chi = (delta.dot(&(h * delta))).max(0.0).sqrt() / sigma_r;
        let (tl, sl) = (
            t.levels.last().ok_or("no level")?,
            s.levels.last().ok_or("no level")?,
        );
        let (kk, hp) = stiffness(
            &tl.prepared,
            &sl.prepared,
            &r.target_from_source,
            c.dist_factor * v,
        );
        let ki = kk.try_inverse().unwrap_or_else(Mat6::zeros);
        let cov_s = ki * hp * ki * sigma_r * sigma_r;
        let chi_s = cov_s
            .try_inverse()
            .map_or(f64::NAN, |ci| delta.dot(&(ci * delta)).max(0.0).sqrt());
        let chi_p = delta.dot(&(hp * delta)).max(0.0).sqrt() / sigma_r;
        eprintln!(
            "  {i}-{j} chi with the point-to-plane H {chi_p:.1}, with the sandwich K⁻¹HK⁻¹ {chi_s:.1}"
        );
        println!(
            "{i}-{j}  {ovl:.2}  {:.4}  {:.3}  {:.4}  {:.4}  {chi:6.1}  {:3}  {ms:.0}",
            d.rotation_rad.to_degrees(),
            d.translation_m * 1e3,
            block(0).to_degrees(),
            block(3) * 1e3,
            r.iterations
        );
        sr += d.rotation_rad.to_degrees();
        rots.push(d.rotation_rad.to_degrees());
        st += d.translation_m * 1e3;
        sms += ms;
    }
    let n = chosen.len().max(1) as f64;
    rots.sort_by(f64::total_cmp);
    println!(
        "median {:.4} deg, over 0.1 deg: {}, mean {:.4} deg {:.3} mm {:.0} ms per pair",
        rots.get(rots.len() / 2).copied().unwrap_or(0.0),
        rots.iter().filter(|&&r| r > 0.1).count(),
        sr / n,
        st / n,
        sms / n
    );
    Ok(())
}
