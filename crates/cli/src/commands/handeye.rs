//! `cellscan handeye`: the camera's place on the flange (or in the cell) from robot and target poses.

use crate::args::HandeyeArgs;
use crate::output::print_json;
use crate::{bad_input, config};
use anyhow::Result;
use cellscan_calib::{
    HandEye, HandEyeParams, Method, Mount, NoiseModel, RefineParams, ScanParams, calibrate,
    calibrate_from_scans, parse_camodocal_stations, parse_stations,
};
use cellscan_geom::{Iso3, LengthUnit, pose_difference};
use serde_json::{Value, json};
use std::path::Path;

pub(crate) fn matrix(a_from_b: &Iso3) -> Value {
    let m = a_from_b.to_homogeneous();
    json!({ "matrix": (0..4).map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]]).collect::<Vec<_>>() })
}

pub(crate) fn hand_eye_json(h: &HandEye) -> Value {
    match h {
        HandEye::EyeInHand(e) => json!({
            "flange_from_camera": matrix(&e.flange_from_camera),
            "base_from_target": matrix(&e.base_from_target),
        }),
        HandEye::EyeToHand(e) => json!({
            "base_from_camera": matrix(&e.base_from_camera),
            "flange_from_target": matrix(&e.flange_from_target),
        }),
    }
}

pub fn run(args: &HandeyeArgs) -> Result<()> {
    let pairs = match (&args.pairs, &args.scans) {
        (_, Some(views)) => return run_scans(args, views),
        (Some(p), None) => p,
        (None, None) => bad_input!("give PAIRS.json or --scans VIEWS.json"),
    };
    let unit = config::unit("unit", args.unit.as_deref())?.unwrap_or(LengthUnit::Metre);
    let text = cellscan_io::read_text_file(pairs)?;
    let file = pairs.display().to_string();
    let is_yaml = matches!(
        pairs
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("yml" | "yaml")
    );
    let (stations, names, file_mount, mut warnings) = if is_yaml {
        let stations = parse_camodocal_stations(&text, &file)?;
        let names = (0..stations.len()).map(|i| i.to_string()).collect();
        (stations, names, None, Vec::new())
    } else {
        let set = parse_stations(&text, &file, unit)?;
        (
            set.stations,
            set.names,
            set.mount,
            set.warnings.iter().map(ToString::to_string).collect(),
        )
    };
    let mount = if args.eye_to_hand {
        Mount::EyeToHand
    } else if args.eye_in_hand {
        Mount::EyeInHand
    } else {
        file_mount.unwrap_or(Mount::EyeInHand)
    };
    let methods = if args.method == "all" {
        Method::ALL.to_vec()
    } else {
        match Method::from_name(&args.method) {
            Some(m) => vec![m],
            None => bad_input!(
                "--method {}: expected all, tsai, park, horaud, andreff, daniilidis or shah",
                args.method
            ),
        }
    };
    let params = HandEyeParams {
        methods,
        refine: Some(refine_params(&args.noise)?),
        ..HandEyeParams::default()
    };
    let report = calibrate(&stations, mount, &params)?;
    warnings.extend(report.warnings.iter().map(ToString::to_string));
    let station_rows: Vec<Value> = report
        .stations
        .iter()
        .map(|s| {
            json!({
                "station": names.get(s.index).cloned().unwrap_or_else(|| s.index.to_string()),
                "rotation_deg": s.rotation_rad.to_degrees(),
                "translation_mm": s.translation_m * 1e3,
                "score": s.score,
                "weight": s.weight,
            })
        })
        .collect();
    let mut out = json!({
        "mount": mount.name(),
        "method": report.method.name(),
        "refined": report.refined.is_some(),
        "unit": "m",
        "result": hand_eye_json(&report.hand_eye),
        "stations": station_rows,
        "warnings": warnings,
    });
    if let Some(r) = &report.refined {
        // The noise the refinement fitted (stations of weight 0 were rejected as outliers).
        out["noise"] = json!({
            "model": r.noise.model.name(),
            "rotation_sigma_deg": r.rotation_sigma_rad.to_degrees(),
            "translation_sigma_mm": r.translation_sigma_m * 1e3,
        });
        if let Some(sigma) = r.noise.robot_rotation_sigma_rad {
            // The with-robot model: the flange's orientation error, besides the target poses' noise.
            out["noise"]["robot_rotation_sigma_deg"] = json!(sigma.to_degrees());
        }
    }
    if args.method == "all" {
        out["solutions"] = report
            .solutions
            .iter()
            .map(|s| json!({ "method": s.method.name(), "result": hand_eye_json(&s.hand_eye) }))
            .collect();
    }
    if let Some(path) = &args.output {
        let text = serde_json::to_string_pretty(&out)? + "\n";
        cellscan_io::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    if args.json {
        return print_json(&out);
    }
    let x = match &report.hand_eye {
        HandEye::EyeInHand(e) => ("flange_from_camera", e.flange_from_camera),
        HandEye::EyeToHand(e) => ("base_from_camera", e.base_from_camera),
    };
    let worst = report
        .stations
        .iter()
        .map(|s| s.translation_m)
        .fold(0.0, f64::max);
    let mut text = format!(
        "{} ({} seed{}): rotation {:.3} deg, translation [{:.2}, {:.2}, {:.2}] mm; {} stations, worst residual {:.2} mm\n",
        x.0,
        report.method.name(),
        if report.refined.is_some() {
            ", refined"
        } else {
            ""
        },
        x.1.rotation.angle().to_degrees(),
        x.1.translation.x * 1e3,
        x.1.translation.y * 1e3,
        x.1.translation.z * 1e3,
        report.stations.len(),
        worst * 1e3
    );
    if let Some(r) = &report.refined {
        let rejected = r.weights.iter().filter(|&&w| w == 0.0).count();
        let robot = r.noise.robot_rotation_sigma_rad.map_or(String::new(), |s| {
            format!(", robot orientation {:.3} deg", s.to_degrees())
        });
        text.push_str(&format!(
            "noise ({}): target poses {:.3} deg, {:.3} mm{robot}; {rejected} station{} rejected\n",
            r.noise.model.name(),
            r.rotation_sigma_rad.to_degrees(),
            r.translation_sigma_m * 1e3,
            if rejected == 1 { "" } else { "s" }
        ));
    }
    for w in &warnings {
        text.push_str(&format!("warning: {w}\n"));
    }
    crate::output::emit(&text)
}

/// The refinement with `--noise`'s model (`auto`: chosen by BIC).
fn refine_params(noise: &str) -> Result<RefineParams> {
    let noise_model = match noise {
        "auto" => None,
        name => match NoiseModel::from_name(name) {
            Some(m) => Some(m),
            None => {
                bad_input!("--noise {name}: expected auto, isotropic, per-axis, full or with-robot")
            }
        },
    };
    Ok(RefineParams {
        noise_model,
        ..RefineParams::default()
    })
}

/// `--scans VIEWS.json`: hand-eye from scans of a fixed object (no target).
fn run_scans(args: &HandeyeArgs, views: &Path) -> Result<()> {
    let set = cellscan_calib::load_scans(views)?;
    let mut params = ScanParams::default();
    if let Some(v) = config::length("voxel", args.voxel.as_deref())? {
        if !(v.is_finite() && v > 0.0) {
            bad_input!("--voxel {v} m: must be a positive length");
        }
        params.voxel_m = v;
    }
    if args.method != "all" {
        match Method::from_name(&args.method) {
            Some(m) => params.handeye.methods = vec![m],
            None => bad_input!(
                "--method {}: expected all, tsai, park, horaud, andreff, daniilidis or shah",
                args.method
            ),
        }
    }
    params.handeye.refine = Some(refine_params(&args.noise)?);
    let report = calibrate_from_scans(&set, &params)?;
    let mount = report.hand_eye.mount();
    let warnings: Vec<String> = report
        .from_motions
        .warnings
        .iter()
        .map(ToString::to_string)
        .collect();
    let name = |k: usize| set.views[k].name.clone();
    let joint = report.joint.as_ref().map(|j| {
        json!({
            "iterations": j.iterations,
            "converged": j.converged,
            "initial_rmse_mm": j.initial_rmse_m * 1e3,
            "final_rmse_mm": j.final_rmse_m * 1e3,
            "pairs": j.pairs.iter().map(|p| json!({
                "i": name(p.i), "j": name(p.j), "matched": p.matched, "rmse_mm": p.rmse_m * 1e3,
            })).collect::<Vec<_>>(),
        })
    });
    let edges: Vec<Value> = report
        .edges
        .iter()
        .map(|e| {
            json!({
                "i": name(e.i), "j": name(e.j), "overlap": e.overlap, "fitness": e.fitness,
                "rmse_mm": e.rmse_m * 1e3, "status": format!("{:?}", e.status),
            })
        })
        .collect();
    let x = report.hand_eye.camera_transform();
    let x1 = report.from_motions.hand_eye.camera_transform();
    let moved = pose_difference(&x, &report.start);
    let out = json!({
        "mount": mount.name(),
        "method": "scans",
        "unit": "m",
        "result": hand_eye_json(&report.hand_eye),
        "start": matrix(&report.start),
        "from_motions": {
            "method": report.from_motions.method.name(),
            "result": hand_eye_json(&report.from_motions.hand_eye),
        },
        "joint": joint,
        "anchor": name(report.anchor),
        "views_used": report.used.iter().map(|&k| name(k)).collect::<Vec<_>>(),
        "edges": edges,
        "warnings": warnings,
    });
    if let Some(path) = &args.output {
        let text = serde_json::to_string_pretty(&out)? + "\n";
        cellscan_io::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    if args.json {
        return print_json(&out);
    }
    let label = match mount {
        Mount::EyeInHand => "flange_from_camera",
        Mount::EyeToHand => "base_from_camera",
    };
    let step = pose_difference(&x, &x1);
    let mut text = format!(
        "{label} (scans, {} of {} views): rotation {:.3} deg, translation [{:.2}, {:.2}, {:.2}] mm; \
         {:.3} deg / {:.2} mm from the start guess, {:.3} deg / {:.2} mm from AX = XB ({})\n",
        report.used.len(),
        set.views.len(),
        x.rotation.angle().to_degrees(),
        x.translation.x * 1e3,
        x.translation.y * 1e3,
        x.translation.z * 1e3,
        moved.rotation_rad.to_degrees(),
        moved.translation_m * 1e3,
        step.rotation_rad.to_degrees(),
        step.translation_m * 1e3,
        report.from_motions.method.name(),
    );
    if let Some(j) = &report.joint {
        text.push_str(&format!(
            "joint refinement: {} pairs, point-to-plane RMS {:.3} -> {:.3} mm, {} iterations{}\n",
            j.pairs.len(),
            j.initial_rmse_m * 1e3,
            j.final_rmse_m * 1e3,
            j.iterations,
            if j.converged { "" } else { " (not converged)" }
        ));
    }
    for w in &warnings {
        text.push_str(&format!("warning: {w}\n"));
    }
    crate::output::emit(&text)
}
