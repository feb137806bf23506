//! `cellscan calibrate`: the cell against its CAD (three-plane corners), and off-line programs moved
//! into the real frame.

use crate::output::print_json;
use crate::{bad_input, config, say};
use anyhow::{Context, Result};
use cellscan_calib::{
    CadParams, CadStart, PoseListFormat, Similarity, calibrate_to_cad, move_poses, parse_pose_list,
    write_pose_list,
};
use cellscan_geom::{LengthUnit, Point3, RobotConvention, format_pose_xyzrpy_json};
use cellscan_io::ReadOptions;
use clap::Args;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// `cellscan calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The CAD mesh of the cell (STL, OBJ, PLY).
    #[arg(long)]
    pub cad: PathBuf,
    /// Unit of the CAD's coordinates (STL has none): m, cm, mm, in, ft. Default metres.
    #[arg(long)]
    pub cad_unit: Option<String>,
    /// The scan of the real cell (PLY, PCD, XYZ, E57).
    #[arg(long)]
    pub scan: PathBuf,
    /// Unit of the scan's coordinates (and of the written transform). Default metres.
    #[arg(long)]
    pub scan_unit: Option<String>,
    /// Start from this scan_from_cad pose file (any cellscan pose form; translation in the scan's unit
    /// unless the file says). Without --init, --pairs or --global the start is identity.
    #[arg(long, conflicts_with_all = ["pairs", "global"])]
    pub init: Option<PathBuf>,
    /// Start from picked point pairs: {"pairs": [{"cad": [x,y,z], "scan": [x,y,z]}, ...]}, CAD points
    /// in the CAD's unit, scan points in the scan's (or both in "unit").
    #[arg(long, conflicts_with = "global")]
    pub pairs: Option<PathBuf>,
    /// Start from global registration (FPFH + RANSAC) of the scan to the sampled CAD.
    #[arg(long)]
    pub global: bool,
    /// Estimate a scale too (a similarity), when the units are uncertain.
    #[arg(long)]
    pub scale: bool,
    /// Refine with dense point-to-plane alignment of the scan to the CAD surface.
    #[arg(long)]
    pub dense: bool,
    /// Skip the coarse ICP stage (the start is already within a few millimetres).
    #[arg(long)]
    pub no_coarse: bool,
    /// Largest radius around a corner to gather scan points in (e.g. 10cm). Default 15 cm.
    #[arg(long)]
    pub radius: Option<String>,
    /// Smallest angle between a corner's plane normals, degrees. Default 25.
    #[arg(long)]
    pub min_angle_deg: Option<f64>,
    /// Write the calibration (scan_from_cad, corners, summary) as JSON.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write the Markdown report (per-corner table before/after).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// An off-line program in the CAD frame: JSON pose list or cellscan CSV.
    #[arg(long, requires = "program_out")]
    pub program: Option<PathBuf>,
    /// Where to write the program moved into the real (scan) frame.
    #[arg(long, requires = "program")]
    pub program_out: Option<PathBuf>,
    /// Write the moved program for this robot (dobot, ur, kuka, abb, csv) instead of the input's form.
    #[arg(long, requires = "program")]
    pub robot: Option<String>,
    /// Write the correction as a user frame {"xyzrpy", "convention"} (in the scan's unit).
    #[arg(long)]
    pub user_frame: Option<PathBuf>,
    /// The user frame's angle convention (dobot, kuka, abb, ur, ...). Default kuka.
    #[arg(long, requires = "user_frame")]
    pub convention: Option<String>,
    /// Print the calibration as JSON.
    #[arg(long)]
    pub json: bool,
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    cellscan_io::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

fn point(v: &Value, place: &str, scale: f64) -> Result<Point3> {
    let a = v.as_array().filter(|a| a.len() == 3);
    let nums: Option<Vec<f64>> =
        a.and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<_>>>());
    match nums {
        Some(n) if n.iter().all(|x| x.is_finite()) => Ok(Point3::new(n[0], n[1], n[2]) * scale),
        _ => bad_input!("{place}: expected [x, y, z]"),
    }
}

fn read_pairs(path: &Path, cad_unit: f64, scan_unit: f64) -> Result<Vec<(Point3, Point3)>> {
    let text = cellscan_io::read_text_file(path)?;
    let v: Value = serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let (cu, su) = match v.get("unit").and_then(Value::as_str) {
        Some(u) => {
            let m = u
                .parse::<LengthUnit>()
                .with_context(|| format!("{}: unit", path.display()))?
                .metres();
            (m, m)
        }
        None => (cad_unit, scan_unit),
    };
    let Some(list) = v.get("pairs").and_then(Value::as_array) else {
        bad_input!(
            "{}: expected {{\"pairs\": [{{\"cad\": [x,y,z], \"scan\": [x,y,z]}}, ...]}}",
            path.display()
        );
    };
    list.iter()
        .enumerate()
        .map(|(i, p)| {
            let place = |f: &str| format!("{}: pairs[{i}].{f}", path.display());
            Ok((
                point(p.get("cad").unwrap_or(&Value::Null), &place("cad"), cu)?,
                point(p.get("scan").unwrap_or(&Value::Null), &place("scan"), su)?,
            ))
        })
        .collect()
}

pub fn run(args: &CalibrateArgs) -> Result<()> {
    let cad_unit = config::unit("cad-unit", args.cad_unit.as_deref())?;
    let scan_unit = config::unit("scan-unit", args.scan_unit.as_deref())?;
    let scan_m = scan_unit.map_or(1.0, LengthUnit::metres);
    let cad = cellscan_io::read_mesh(
        &args.cad,
        &ReadOptions {
            unit: cad_unit,
            ..ReadOptions::default()
        },
    )?;
    // Only the positions are used: read them a chunk at a time (a binary PLY is never whole in
    // memory, nor its normals, colors and intensities).
    let mut positions = Vec::new();
    crate::scan_read::for_each_chunk(
        &args.scan,
        &ReadOptions {
            unit: scan_unit,
            ..ReadOptions::default()
        },
        args.json,
        "scan",
        |chunk, total| {
            if positions.is_empty() {
                positions.reserve_exact(usize::try_from(total).unwrap_or(0));
            }
            positions.extend_from_slice(&chunk.positions);
            Ok(())
        },
    )?;
    let scan = cellscan_cloud::PointCloud::from_positions(positions);
    let mut params = CadParams {
        dense: args.dense,
        coarse: !args.no_coarse,
        ..CadParams::default()
    };
    params.pairs.with_scale = args.scale;
    if let Some(r) = config::length("radius", args.radius.as_deref())? {
        if r <= 0.0 {
            bad_input!("--radius must be positive");
        }
        params.corners.max_radius_m = r;
    }
    if let Some(a) = args.min_angle_deg {
        if !(a > 0.0 && a < 90.0) {
            bad_input!("--min-angle-deg must be in (0, 90)");
        }
        params.corners.min_angle_rad = a.to_radians();
    }
    let start = if let Some(path) = &args.init {
        let pose = cellscan_io::read_pose_file(path)?;
        CadStart::Init(pose.in_metres(scan_unit.unwrap_or(LengthUnit::Metre)))
    } else if let Some(path) = &args.pairs {
        CadStart::Pairs(read_pairs(
            path,
            cad_unit.map_or(1.0, LengthUnit::metres),
            scan_m,
        )?)
    } else if args.global {
        CadStart::Global
    } else {
        CadStart::Init(cellscan_geom::Iso3::identity())
    };
    let calib = calibrate_to_cad(&cad, &scan, start, &params).with_context(|| {
        format!(
            "calibrating {} against {}",
            args.scan.display(),
            args.cad.display()
        )
    })?;
    let json = calib.to_json(scan_unit);
    if let Some(path) = &args.output {
        write_text(path, &(serde_json::to_string_pretty(&json)? + "\n"))?;
    }
    if let Some(path) = &args.report {
        write_text(path, &calib.to_markdown(scan_unit))?;
    }
    let scan_from_cad = Similarity {
        iso: calib.scan_from_cad,
        scale: calib.scale,
    };
    if let (Some(input), Some(output)) = (&args.program, &args.program_out) {
        let text = cellscan_io::read_text_file(input)?;
        let list = parse_pose_list(&text, &input.display().to_string())?;
        let format = match &args.robot {
            Some(r) => PoseListFormat::Robot(r.parse().with_context(|| "--robot")?),
            None => list.format,
        };
        let moved = move_poses(&list.program, &scan_from_cad);
        write_text(
            output,
            &write_pose_list(&moved, format, list.unit, &output.display().to_string())?,
        )?;
    }
    if let Some(path) = &args.user_frame {
        let convention: RobotConvention = args
            .convention
            .as_deref()
            .unwrap_or("kuka")
            .parse()
            .context("--convention")?;
        let mut iso = calib.scan_from_cad;
        iso.translation.vector /= scan_m;
        write_text(path, &format_pose_xyzrpy_json(&iso, convention, scan_unit))?;
    }
    if args.json {
        return print_json(&json);
    }
    let s = &calib.summary;
    let k = 1000.0;
    say!(
        "{} of {} corners found, {} used; residual before {:.3} mm mean, after {:.4} mm mean / {:.4} mm max; leave-one-out {:.4} mm mean; noise {:.3} mm; {:.2} s",
        s.found,
        s.cad_corners,
        s.used,
        s.before.mean_m * k,
        s.after.mean_m * k,
        s.after.max_m * k,
        s.leave_one_out.mean_m * k,
        s.noise_m * k,
        s.time_s
    )?;
    for w in &s.warnings {
        say!("warning: {w}")?;
    }
    Ok(())
}
