//! cellscan on the exact inputs of `../shared/bench/peer_bench.py --dump DIR` (two-stage protocol).
//!
//! `cargo bench -p cellscan-register --bench peer_protocol -- DIR [--reps N] [--only NAME]`
//! Registration only is timed (both stages, on `*_coarse.ply` then `*_down.ply`); normals, covariances
//! and kd-trees are built beforehand. Prints time / iterations / rotation and translation error per method.
//! The classic methods stop on small_gicp's step criteria (0.1°, 1e-3 mm) or Open3D's relative change
//! (1e-6), whichever comes first; cellscan ICP uses its own per-stage tolerances (`--coarse-tol`,
//! `--fine-tol`; `--kappa`, `--fine symmetric|frozen|p2plane|gicp`, `--border R|off` select variants,
//! `--denoise X|--no-denoise` and `--model-knn K|off` set the finest stage's projections,
//! `--low-noise` starts from [`CellscanParams::low_noise`] instead of the default, `--from-gt` starts
//! every method at the truth).

use cellscan_geom::{Iso3, LengthUnit, parse_pose, pose_difference};
use cellscan_io::{ReadOptions, read_cloud};
use cellscan_register::{
    AlignParams, CellscanParams, CorrespondenceParams, DeltaCriteria, Denoised, FineResidual,
    Level, Method, PrepareParams, Prepared, Pyramid, align_cellscan_pyramids, align_prepared,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn pose(dir: &Path, name: &str) -> Res<Iso3> {
    let text = std::fs::read_to_string(dir.join(name))?;
    Ok(parse_pose(&text)?.in_metres(LengthUnit::Millimetre))
}

fn prepared(dir: &Path, name: &str, knn: usize) -> Res<Prepared> {
    let opts = ReadOptions {
        unit: Some(LengthUnit::Millimetre),
        ..ReadOptions::default()
    };
    let cloud = read_cloud(&dir.join(name), &opts)?;
    let needs = cellscan_cloud::Attributes {
        normals: true,
        covariances: true,
        ..Default::default()
    };
    let prepare = PrepareParams {
        knn,
        ..PrepareParams::default()
    };
    Ok(Prepared::with_attributes(cloud, needs, true, &prepare)?)
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let dir = PathBuf::from(
        args.first()
            .ok_or("usage: peer_protocol DIR [--reps N] [--only NAME]")?,
    );
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let reps: usize = flag("--reps").map_or(Ok(5), |s| s.parse())?;
    let only = flag("--only");
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("params.json"))?)?;
    let reg = &p["registration"];
    let mm = |k: &str, d: f64| reg[k].as_f64().unwrap_or(d) / 1000.0;
    let (voxel_f, voxel_c) = (mm("voxel_f", 1.0), mm("voxel_c", 4.0));
    let (corr_c, corr_f) = (mm("max_corr_c", 20.0), mm("max_corr_f", 3.0));
    let max_iter = reg["max_iter_per_stage"].as_u64().unwrap_or(50) as u32;
    let knn = reg["knn"].as_u64().unwrap_or(20) as usize;
    println!(
        "threads {} reps {reps} voxel {voxel_f} / {voxel_c} m, corr {corr_f} / {corr_c} m",
        rayon::current_num_threads()
    );
    let noise = |d: &Option<Denoised>| {
        d.as_ref().map(|d| {
            let border = d.one_sided.iter().filter(|&&x| x > 0.3).count();
            (
                d.noise_m * 1e3,
                d.growth,
                border as f64 / d.one_sided.len().max(1) as f64,
            )
        })
    };
    println!(
        "| dataset | method | min ms | med ms | it | rot err deg | trans err mm | fitness | stop |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    // `--mode synth` dumps hold the panel pairs; `--mode files` dumps one real pair.
    let pairs = if dir.join("gt_source_to_target.json").exists() {
        vec![(
            "source->target",
            "source",
            "target",
            "gt_source_to_target.json",
            "init_source_to_target.json",
        )]
    } else {
        vec![
            (
                "view1->view0",
                "view1",
                "view0",
                "gt_view1_to_view0.json",
                "init_view1_to_view0.json",
            ),
            (
                "scan0->CAD",
                "view0",
                "cad",
                "gt_view0_to_cad.json",
                "init_view0_to_cad.json",
            ),
        ]
    };
    for (label, src, tgt, gt, init) in pairs {
        let (gt, init) = (pose(&dir, gt)?, pose(&dir, init)?);
        let init = if args.iter().any(|a| a == "--from-gt") {
            gt
        } else {
            init
        };
        let sc = prepared(&dir, &format!("{src}_coarse.ply"), knn)?;
        let sf = prepared(&dir, &format!("{src}_down.ply"), knn)?;
        let tc = prepared(&dir, &format!("{tgt}_coarse.ply"), knn)?;
        let tf = prepared(&dir, &format!("{tgt}_down.ply"), knn)?;
        let low_noise = args.iter().any(|a| a == "--low-noise");
        let base = if low_noise {
            CellscanParams::low_noise()
        } else {
            CellscanParams::default()
        };
        let fine_knn: usize =
            flag("--fine-knn").map_or(Ok(base.prepare.finest_knn.unwrap_or(knn)), |s| s.parse())?;
        let cell = |p: &Prepared, name: &str| -> Res<Prepared> {
            if fine_knn == knn {
                Ok(p.clone())
            } else {
                prepared(&dir, name, fine_knn)
            }
        };
        let tf2 = cell(&tf, &format!("{tgt}_down.ply"))?;
        let sf2 = cell(&sf, &format!("{src}_down.ply"))?;
        // As Pyramid::build with cellscan ICP's PrepareParams: the finest level's denoised copy is
        // preprocessing (like its normals and kd-tree), not timed.
        let pyramid = |c: &Prepared, f: &Prepared| -> Res<Pyramid> {
            Ok(Pyramid {
                levels: vec![
                    Level::new(voxel_c, c.clone(), None),
                    Level::new(voxel_f, f.clone(), Some(Denoised::new(f, fine_knn)?)),
                ],
            })
        };
        let (tp, sp) = (pyramid(&tc, &tf2)?, pyramid(&sc, &sf2)?);
        // Step 4b's plane fits of a scan against a model are preprocessing too (not timed here;
        // `--time-model-fit` leaves them to the first timed run).
        if let Some(k) = base
            .model_knn
            .filter(|_| !args.iter().any(|a| a == "--time-model-fit"))
        {
            let t0 = Instant::now();
            sp.levels[1].model_fit(k)?;
            eprintln!(
                "{label}: source plane fits (k = {k}) {:.1} ms",
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
        eprintln!(
            "{label}: finest noise (mm, growth, one-sided > 0.3) target {:?} source {:?}",
            noise(&tp.levels[1].denoised),
            noise(&sp.levels[1].denoised)
        );
        for method in [
            Method::PointToPoint,
            Method::PointToPlane,
            Method::Symmetric,
            Method::Gicp,
            Method::Cellscan,
        ] {
            let name = format!("{method:?}");
            if only.as_ref().is_some_and(|o| !name.eq_ignore_ascii_case(o)) {
                continue;
            }
            let params = |max_dist_m| AlignParams {
                method,
                correspondences: CorrespondenceParams {
                    max_dist_m,
                    ..CorrespondenceParams::default()
                },
                // small_gicp's step criteria (0.1 deg, 1e-3 mm) or Open3D's relative change (1e-6).
                stop: DeltaCriteria {
                    rotation_eps_rad: 0.1f64.to_radians(),
                    translation_eps_m: 1e-6,
                    relative_error_eps: 1e-6,
                    max_iterations: max_iter,
                },
                ..AlignParams::default()
            };
            let defaults = base.clone();
            let cellscan = CellscanParams {
                max_dist_m: Some(corr_c),
                max_iterations: max_iter,
                coarse_tolerance: flag("--coarse-tol")
                    .map_or(Ok(defaults.coarse_tolerance), |s| s.parse())?,
                fine_tolerance: flag("--fine-tol")
                    .map_or(Ok(defaults.fine_tolerance), |s| s.parse())?,
                kernel_kappa: flag("--kappa").map_or(Ok(defaults.kernel_kappa), |s| s.parse())?,
                fine_kernel_kappa: match flag("--fine-kappa") {
                    None => defaults.fine_kernel_kappa,
                    Some(s) if s == "ls" => None,
                    Some(s) => Some(s.parse()?),
                },
                denoise_min_noise: if args.iter().any(|a| a == "--no-denoise") {
                    None
                } else {
                    flag("--denoise")
                        .map_or(Ok(defaults.denoise_min_noise), |s| s.parse().map(Some))?
                },
                fine_residual: match flag("--fine").as_deref() {
                    Some("p2plane") => FineResidual::PointToPlane,
                    Some("gicp") => FineResidual::Gicp,
                    Some("symmetric") => FineResidual::Symmetric,
                    Some("frozen") => FineResidual::FrozenSymmetric,
                    _ => defaults.fine_residual,
                },
                model_knn: match flag("--model-knn").as_deref() {
                    None => defaults.model_knn,
                    Some("off") => None,
                    Some(s) => Some(s.parse()?),
                },
                border_ratio: match flag("--border").as_deref() {
                    None => defaults.border_ratio,
                    Some("off") => None,
                    Some(s) => Some(s.parse()?),
                },
                ..defaults
            };
            let run = || -> Res<(Iso3, [u32; 2], f64, String)> {
                if method == Method::Cellscan {
                    let r = align_cellscan_pyramids(&tp, &sp, init, &cellscan)?;
                    return Ok((
                        r.target_from_source,
                        [0, r.iterations],
                        r.fitness,
                        r.stop.as_str().into(),
                    ));
                }
                let c = align_prepared(&tc, &sc, init, &params(corr_c))?;
                let f = align_prepared(&tf, &sf, c.target_from_source, &params(corr_f))?;
                Ok((
                    f.target_from_source,
                    [c.iterations, f.iterations],
                    f.fitness,
                    format!("{}/{}", c.stop.as_str(), f.stop.as_str()),
                ))
            };
            let mut times = Vec::new();
            let mut out = None;
            for _ in 0..reps {
                let t0 = Instant::now();
                out = Some(run()?);
                times.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            let (t, it, fitness, stop) = out.ok_or("no reps")?;
            let d = pose_difference(&t, &gt);
            println!(
                "| {label} | {name} | {:.1} | {:.1} | {:?} | {:.4} | {:.3} | {fitness:.3} | {stop} |",
                times[0],
                times[times.len() / 2],
                it,
                d.rotation_rad.to_degrees(),
                d.translation_m * 1e3
            );
        }
    }
    Ok(())
}
