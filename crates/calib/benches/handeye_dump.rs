//! Hand-eye accuracy and time per call on the trials of `peer_bench.py --mode handeye --dump DIR`,
//! next to OpenCV's answers for the same trials (`opencv_NNN.json`, written by the timed peer run).
//!
//! `cargo bench -p cellscan-calib --bench handeye_dump -- DIR`. Errors are on `flange_from_camera`
//! (rotation: angle of `R_estᵀ R_true`, translation `|t_est − t_true|`), as the peers' rows. Timing
//! follows the peers' protocol: trial 0 is timed `REPS` times, the others once; min and median over all.

use cellscan_calib::{
    Chain, HandEyeParams, Method, Mount, NoiseModel, RefineParams, calibrate, parse_stations,
};
use cellscan_geom::{Iso3, LengthUnit, parse_pose, pose_difference};
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Instant;

const REPS: usize = 5;

#[derive(Default)]
struct Row {
    rot_deg: Vec<f64>,
    trans_mm: Vec<f64>,
    time_s: Vec<f64>,
}

fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len().max(1);
    // The mean of the two middle values for an even count, as numpy's median (the peers' rows).
    let median = match s.len() {
        0 => f64::NAN,
        len if len % 2 == 0 => 0.5 * (s[len / 2 - 1] + s[len / 2]),
        len => s[len / 2],
    };
    (
        s.first().copied().unwrap_or(f64::NAN),
        median,
        s.iter().sum::<f64>() / n as f64,
        s.last().copied().unwrap_or(f64::NAN),
    )
}

fn pose(v: &Value) -> Iso3 {
    parse_pose(&v.to_string())
        .expect("dump pose")
        .in_metres(LengthUnit::Millimetre)
}

fn main() {
    let dir = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .unwrap_or_else(|| "target/bench/handeye".into());
    let mut rows: BTreeMap<String, Row> = BTreeMap::new();
    let mut ours = |name: &str, trial: usize, truth: &Iso3, f: &dyn Fn() -> Iso3| {
        let reps = if trial == 0 { REPS } else { 1 };
        let row = rows.entry(format!("cellscan_{name}")).or_default();
        let mut x = Iso3::identity();
        for _ in 0..reps {
            let t0 = Instant::now();
            x = f();
            row.time_s.push(t0.elapsed().as_secs_f64());
        }
        let d = pose_difference(&x, truth);
        row.rot_deg.push(d.rotation_rad.to_degrees());
        row.trans_mm.push(d.translation_m * 1e3);
    };
    let mut opencv: BTreeMap<String, Row> = BTreeMap::new();
    let mut trial = 0;
    loop {
        let path = format!("{dir}/trial_{trial:03}.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            break;
        };
        let set = parse_stations(&text, &path, LengthUnit::Millimetre).expect("trial file");
        let truth: Value = serde_json::from_str(
            &std::fs::read_to_string(format!("{dir}/truth_{trial:03}.json")).expect("truth"),
        )
        .expect("truth json");
        let x_true = pose(&truth["flange_from_camera"]);
        let chain = Chain::new(Mount::EyeInHand, &set.stations);
        for m in Method::ALL {
            ours(m.name(), trial, &x_true, &|| {
                m.solve(&chain).expect("solver").0
            });
        }
        let all = HandEyeParams::default();
        ours("refined(all solvers)", trial, &x_true, &|| {
            calibrate(&set.stations, Mount::EyeInHand, &all)
                .expect("calibrate")
                .hand_eye
                .camera_transform()
        });
        let shah = HandEyeParams {
            methods: vec![Method::Shah],
            ..Default::default()
        };
        ours("refined(shah seed)", trial, &x_true, &|| {
            calibrate(&set.stations, Mount::EyeInHand, &shah)
                .expect("calibrate")
                .hand_eye
                .camera_transform()
        });
        let given = HandEyeParams {
            refine: Some(RefineParams {
                rotation_sigma_rad: Some(0.1f64.to_radians()),
                translation_sigma_m: Some(0.0005),
                ..Default::default()
            }),
            ..Default::default()
        };
        ours("refined(all, sigma given)", trial, &x_true, &|| {
            calibrate(&set.stations, Mount::EyeInHand, &given)
                .expect("calibrate")
                .hand_eye
                .camera_transform()
        });
        let robust_only = HandEyeParams {
            refine: Some(RefineParams {
                ml_rounds: 0,
                ..Default::default()
            }),
            ..Default::default()
        };
        ours("refined(all, robust stage only)", trial, &x_true, &|| {
            calibrate(&set.stations, Mount::EyeInHand, &robust_only)
                .expect("calibrate")
                .hand_eye
                .camera_transform()
        });
        let isotropic = HandEyeParams {
            refine: Some(RefineParams {
                noise_model: Some(NoiseModel::Isotropic),
                ..Default::default()
            }),
            ..Default::default()
        };
        ours("refined(all, isotropic noise)", trial, &x_true, &|| {
            calibrate(&set.stations, Mount::EyeInHand, &isotropic)
                .expect("calibrate")
                .hand_eye
                .camera_transform()
        });
        if let Ok(text) = std::fs::read_to_string(format!("{dir}/opencv_{trial:03}.json")) {
            let v: Value = serde_json::from_str(&text).expect("opencv json");
            for m in v["methods"].as_array().into_iter().flatten() {
                let row = opencv
                    .entry(m["method"].as_str().unwrap_or("?").to_string())
                    .or_default();
                row.rot_deg.push(
                    m["flange_from_camera_rot_err_deg"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
                );
                row.trans_mm.push(
                    m["flange_from_camera_trans_err_mm"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
                );
                let times: Vec<f64> = m["time_s"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(Value::as_f64)
                    .collect();
                row.time_s.extend(if trial == 0 {
                    times
                } else {
                    times.into_iter().take(1).collect()
                });
            }
        }
        trial += 1;
    }
    println!("{trial} trials from {dir}");
    println!(
        "| method | rot err deg median / mean / max | trans err mm median / mean / max | time us min / median |"
    );
    println!("|---|---|---|---|");
    for (name, row) in opencv.iter().chain(rows.iter()) {
        let (_, rm, ra, rx) = stats(&row.rot_deg);
        let (_, tm, ta, tx) = stats(&row.trans_mm);
        let (t0, tmed, _, _) = stats(&row.time_s);
        println!(
            "| {name} | {rm:.5} / {ra:.4} / {rx:.4} | {tm:.3} / {ta:.3} / {tx:.3} | {:.1} / {:.1} |",
            t0 * 1e6,
            tmed * 1e6
        );
    }
}
