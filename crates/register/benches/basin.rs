//! Basin of convergence: success rate from 5, 15, 30 and 45 degree starts (random axes through the
//! source centroid, 20-100 mm offsets, `--trials` per level, seeded) on the synthetic panel view pair.
//! Success = under 0.2 degree and 0.5 mm from the truth (the source frame sits at the data, so the
//! translation error is not inflated by a lever arm).
//!
//! `cargo bench -p cellscan-register --bench basin -- [--trials N] [--points N] [--dump DIR] [--only NAME] [--low-noise]`
//! With `--dump DIR` it writes the clouds (PLY, metres) and the starts (JSON) for the peer script.

use cellscan_cloud::PointCloud;
use cellscan_geom::{Iso3, Point3, Vec3, Vec6, pose_difference, se3_exp};
use cellscan_register::{
    AlignParams, CellscanParams, CorrespondenceParams, DeltaCriteria, Method, align,
};
use cellscan_sim::{PanelSampling, Rng, sample_panel};
use std::time::Instant;

fn unit(rng: &mut Rng) -> Vec3 {
    loop {
        let v = Vec3::new(rng.normal(), rng.normal(), rng.normal());
        if v.norm() > 1e-6 {
            return v.normalize();
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let trials: usize = flag("--trials").map_or(Ok(50), |s| s.parse())?;
    let points: usize = flag("--points").map_or(Ok(20_000), |s| s.parse())?;
    let only = flag("--only");
    let target = sample_panel(&PanelSampling {
        points,
        x_range_m: [-0.2, 0.08],
        noise_m: 0.0005,
        seed: 0,
    });
    let view1 = sample_panel(&PanelSampling {
        points,
        x_range_m: [-0.08, 0.2],
        noise_m: 0.0005,
        seed: 1,
    });
    // The source frame: view 1 turned by 20° about its own centroid (truth = its inverse).
    let c: Vec3 = view1
        .positions
        .iter()
        .map(|p| p.coords.cast::<f64>())
        .sum::<Vec3>()
        / view1.len() as f64;
    let source_from_panel = Iso3::translation(c.x, c.y, c.z)
        * se3_exp(&Vec6::new(0.2, -0.25, 0.1, 0.0, 0.0, 0.0))
        * Iso3::translation(-c.x, -c.y, -c.z);
    let source: PointCloud = view1.transformed(&source_from_panel);
    let truth = source_from_panel.inverse();
    let center = truth
        * Point3::from(
            source
                .positions
                .iter()
                .map(|p| p.coords.cast::<f64>())
                .sum::<Vec3>()
                / source.len() as f64,
        );
    let mut rng = Rng::new(2024);
    let levels = [5.0, 15.0, 30.0, 45.0];
    let starts: Vec<Vec<Iso3>> = levels
        .iter()
        .map(|deg: &f64| {
            (0..trials)
                .map(|_| {
                    let (axis, dir) = (unit(&mut rng), unit(&mut rng));
                    let offset = rng.range(0.02, 0.1);
                    let about = Iso3::translation(center.x, center.y, center.z)
                        * Iso3::rotation(axis * deg.to_radians())
                        * Iso3::translation(-center.x, -center.y, -center.z);
                    Iso3::translation(dir.x * offset, dir.y * offset, dir.z * offset)
                        * about
                        * truth
                })
                .collect()
        })
        .collect();
    if let Some(dir) = flag("--dump") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir)?;
        let w = cellscan_io::WriteOptions::default();
        cellscan_io::write_cloud(
            &dir.join("target.ply"),
            &PointCloud::from_positions(target.positions.clone()),
            &w,
        )?;
        cellscan_io::write_cloud(
            &dir.join("source.ply"),
            &PointCloud::from_positions(source.positions.clone()),
            &w,
        )?;
        let mat = |t: &Iso3| {
            let m = t.to_homogeneous();
            (0..4)
                .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        };
        let json = serde_json::json!({
            "truth": mat(&truth),
            "levels_deg": levels,
            "starts": starts.iter().map(|l| l.iter().map(mat).collect::<Vec<_>>()).collect::<Vec<_>>(),
        });
        std::fs::write(dir.join("basin.json"), serde_json::to_string(&json)?)?;
        println!("dumped to {}", dir.display());
    }
    println!(
        "{points} points per view, {trials} trials per level; success = < 0.2 deg and < 0.5 mm"
    );
    println!("| method | 5 deg | 15 deg | 30 deg | 45 deg | mean ms |");
    println!("|---|---|---|---|---|---|");
    for method in [
        Method::Cellscan,
        Method::PointToPoint,
        Method::PointToPlane,
        Method::Symmetric,
        Method::Gicp,
    ] {
        if only
            .as_ref()
            .is_some_and(|o| !format!("{method:?}").eq_ignore_ascii_case(o))
        {
            continue;
        }
        let mut row = format!("| {method:?} |");
        let t0 = Instant::now();
        for level in &starts {
            let mut ok = 0;
            for init in level {
                let params = |voxel_m, max_dist_m| AlignParams {
                    method,
                    voxel_m: Some(voxel_m),
                    correspondences: CorrespondenceParams {
                        max_dist_m,
                        ..CorrespondenceParams::default()
                    },
                    estimate_attributes: true,
                    stop: DeltaCriteria {
                        max_iterations: 50,
                        ..DeltaCriteria::default()
                    },
                    cellscan: if args.iter().any(|a| a == "--low-noise") {
                        CellscanParams::low_noise()
                    } else {
                        CellscanParams::default()
                    },
                    ..AlignParams::default()
                };
                // The peer protocol for the classic methods: 4 mm / 20 mm, then 1 mm / 3 mm.
                let result = if method == Method::Cellscan {
                    align(&target, &source, *init, &params(0.001, 0.02))
                } else {
                    align(&target, &source, *init, &params(0.004, 0.02)).and_then(|c| {
                        align(
                            &target,
                            &source,
                            c.target_from_source,
                            &params(0.001, 0.003),
                        )
                    })
                };
                if let Ok(r) = result {
                    let d = pose_difference(&r.target_from_source, &truth);
                    if d.rotation_rad.to_degrees() < 0.2 && d.translation_m < 0.0005 {
                        ok += 1;
                    }
                }
            }
            row += &format!(" {ok}/{} |", level.len());
        }
        let ms = t0.elapsed().as_secs_f64() * 1e3 / (levels.len() * trials) as f64;
        println!("{row} {ms:.0} |");
    }
    Ok(())
}
