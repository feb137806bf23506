//! `cellscan bag`: RealSense recordings (`.bag`) in: `info` lists the streams, `extract` writes depth
//! PNGs, color images, intrinsics, optional clouds and a view set that `cellscan reconstruct` reads.

use crate::bad_input;
use crate::output::{emit, print_json};
use anyhow::{Context, Result};
use cellscan_bag::{Align, ExtractOptions, Recording, Rig, RobotPoses, TimeSource, extract};
use cellscan_geom::{LengthUnit, rotation_angle_rad};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::Instant;

/// `cellscan bag`.
#[derive(Debug, Args)]
pub struct BagArgs {
    /// What to do with the recording.
    #[command(subcommand)]
    pub action: BagAction,
}

/// The `bag` actions.
#[derive(Debug, Subcommand)]
pub enum BagAction {
    /// Streams, resolutions, frame counts, duration, intrinsics, extrinsics, depth units.
    Info(BagInfoArgs),
    /// Write depth PNGs, color images, intrinsics JSON, optional clouds and a view set.
    Extract(Box<BagExtractArgs>),
}

/// `cellscan bag info`.
#[derive(Debug, Args)]
pub struct BagInfoArgs {
    /// The recording (.bag, as the RealSense Viewer or SDK writes it).
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Registration of depth and color.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AlignArg {
    /// Depth re-rendered into the color camera (views in the color camera frame).
    Color,
    /// Color sampled at the depth pixels (views in the depth camera frame, colored).
    Depth,
}

/// The clock frames and poses are matched on.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TimeArg {
    /// The image header stamp (the frame timestamp).
    Header,
    /// The time the frame was written to the bag (seconds since the recording started).
    Bag,
    /// The host clock at arrival (`system_time` metadata, seconds since 1970).
    System,
}

/// `cellscan bag extract`.
#[derive(Debug, Args)]
pub struct BagExtractArgs {
    /// The recording.
    pub file: PathBuf,
    /// Output folder (created).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Keep every N-th depth frame.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub every: usize,
    /// Depth frames A..B (B excluded; `A..` to the end), counted from 0.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Also write a cloud per view (clouds/*.ply, camera frame, metres).
    #[arg(long)]
    pub clouds: bool,
    /// Register depth and color: `color` (depth into the color camera) or `depth` (color onto the depth).
    #[arg(long, value_enum)]
    pub align: Option<AlignArg>,
    /// The clock frames and robot poses are matched on.
    #[arg(long, value_enum, default_value = "header")]
    pub time: TimeArg,
    /// Largest depth-to-color time difference (e.g. 20ms).
    #[arg(long, default_value = "20ms", value_name = "TIME")]
    pub sync_tolerance: String,
    /// Robot pose log: CSV with `time,x,y,z,qx,qy,qz,qw` or `time,x,y,z,rx,ry,rz` (+ --pose-convention).
    #[arg(long, value_name = "POSES.csv")]
    pub robot_poses: Option<PathBuf>,
    /// Largest frame-to-pose time difference; frames with no pose this close are skipped and named.
    #[arg(long, default_value = "20ms", value_name = "TIME")]
    pub pose_tolerance: String,
    /// Unit of the pose log's x y z (m, mm, ...); default metres.
    #[arg(long, value_name = "UNIT")]
    pub pose_unit: Option<String>,
    /// Angle convention of three-angle rows: dobot, kuka, abb, ur, or an Euler order (intrinsic_zyx, ...).
    #[arg(long, value_name = "NAME")]
    pub pose_convention: Option<String>,
    /// The hand-eye pose file (flange_from_camera; base_from_camera with --eye-to-hand) of the view camera, metres unless the file gives its `unit`.
    #[arg(long, value_name = "POSE.json")]
    pub hand_eye: Option<PathBuf>,
    /// The camera is fixed and the part on the flange: --hand-eye is base_from_camera.
    #[arg(long, requires = "hand_eye")]
    pub eye_to_hand: bool,
    /// The pose log gives the cameras' world_from_camera directly (no hand-eye).
    #[arg(long, conflicts_with = "hand_eye")]
    pub camera_poses: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `cellscan bag`.
pub fn run(args: &BagArgs) -> Result<()> {
    match &args.action {
        BagAction::Info(a) => info(a),
        BagAction::Extract(a) => extract_run(a),
    }
}

/// A duration: `20ms`, `0.02s`, `500us`; a bare number is seconds.
pub(crate) fn duration_s(flag: &str, text: &str) -> Result<f64> {
    let t = text.trim();
    let (num, scale) = [("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9), ("s", 1.0)]
        .iter()
        .find_map(|(suffix, scale)| t.strip_suffix(suffix).map(|n| (n, *scale)))
        .unwrap_or((t, 1.0));
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v * scale),
        _ => bad_input!("--{flag}: `{text}` is not a duration (e.g. 20ms, 0.02s)"),
    }
}

fn frames_range(text: &str) -> Result<(usize, Option<usize>)> {
    let Some((a, b)) = text.split_once("..") else {
        bad_input!("--frames: `{text}` is not a range A..B (e.g. 0..100, 50..)");
    };
    let a = if a.trim().is_empty() {
        Ok(0)
    } else {
        a.trim().parse::<usize>()
    };
    let b = if b.trim().is_empty() {
        Ok(None)
    } else {
        b.trim().parse::<usize>().map(Some)
    };
    match (a, b) {
        (Ok(a), Ok(b)) if b.is_none_or(|b| b > a) => Ok((a, b)),
        _ => bad_input!("--frames: `{text}` is not a range A..B with A < B"),
    }
}

fn info(args: &BagInfoArgs) -> Result<()> {
    let start = Instant::now();
    let rec = Recording::open(&args.file)?;
    let seconds = start.elapsed().as_secs_f64();
    let bag = rec.bag();
    let ds = rec.depth_stream();
    let streams: Vec<Value> = rec
        .streams
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let size = s.frames.first().map(|f| [f.width, f.height]);
            let extrinsics = ds.filter(|&d| d != i).and_then(|d| rec.extrinsics(i, d)).map(|e| {
                let t = e.translation.vector * 1e3;
                json!({ "to_depth_from": s.id.prefix(), "translation_mm": [t.x, t.y, t.z], "rotation_deg": rotation_angle_rad(&e.rotation).to_degrees() })
            });
            json!({
                "stream": s.id.prefix(), "encoding": s.encoding, "fps": s.fps, "size": size,
                "frames": s.frames.len(), "duration_s": s.duration_s(),
                "intrinsics": s.camera.as_ref().map(|c| json!({ "fx": c.fx, "fy": c.fy, "ppx": c.ppx, "ppy": c.ppy, "width": c.width, "height": c.height, "model": c.model.name(), "coeffs": c.coeffs })),
                "depth_units_m": if s.is_depth() { rec.depth_scale(i, 0) } else { None },
                "depth_from_stream": extrinsics,
            })
        })
        .collect();
    let duration = rec
        .streams
        .iter()
        .map(|s| s.duration_s())
        .fold(0.0, f64::max);
    let summary = json!({
        "file": args.file.display().to_string(), "bytes": bag.file_len(), "chunks": bag.chunks().len(),
        "connections": bag.connections().len(), "realsense_file_version": rec.file_version,
        "duration_s": duration, "streams": streams, "warnings": rec.warnings,
        "read": { "seconds": seconds, "decompressed_bytes": bag.bytes_decompressed,
                  "mb_per_s": bag.file_len() as f64 / 1e6 / seconds.max(1e-9) },
    });
    if args.json {
        return print_json(&summary);
    }
    let mut out = format!(
        "{}: {:.1} MB, {} chunks, {} topics, RealSense file version {}, {:.2} s\n",
        args.file.display(),
        bag.file_len() as f64 / 1e6,
        bag.chunks().len(),
        bag.connections().len(),
        rec.file_version.map_or("?".into(), |v| v.to_string()),
        duration
    );
    for (i, s) in rec.streams.iter().enumerate() {
        let size = s
            .frames
            .first()
            .map_or("-".into(), |f| format!("{}x{}", f.width, f.height));
        out += &format!(
            "  {}  {} {} @ {} fps  {} frames  {:.2} s\n",
            s.id,
            s.encoding.as_deref().unwrap_or("?"),
            size,
            s.fps.map_or("?".into(), |f| f.to_string()),
            s.frames.len(),
            s.duration_s()
        );
        match &s.camera {
            Some(c) => {
                out += &format!(
                    "      intrinsics fx {:.3} fy {:.3} ppx {:.3} ppy {:.3}, {}{}\n",
                    c.fx,
                    c.fy,
                    c.ppx,
                    c.ppy,
                    c.model.name(),
                    if c.is_pinhole() {
                        " (no distortion)".to_string()
                    } else {
                        format!(" {:?}", c.coeffs)
                    }
                );
            }
            None => out += "      intrinsics: missing (no info/camera_info message)\n",
        }
        if s.is_depth() {
            out += &match rec.depth_scale(i, 0) {
                Some(u) => format!("      depth units {u} m\n"),
                None => "      depth units: not recorded (0.001 m assumed by extract)\n".into(),
            };
        }
        if let Some(d) = ds.filter(|&d| d != i)
            && let Some(e) = rec.extrinsics(i, d)
        {
            let t = e.translation.vector * 1e3;
            out += &format!(
                "      {}_from_depth: t = [{:.2}, {:.2}, {:.2}] mm, rotation {:.3} deg\n",
                s.id.kind.to_ascii_lowercase(),
                t.x,
                t.y,
                t.z,
                rotation_angle_rad(&e.rotation).to_degrees()
            );
        }
    }
    for w in &rec.warnings {
        out += &format!("warning: {w}\n");
    }
    emit(&out)
}

fn extract_run(args: &BagExtractArgs) -> Result<()> {
    let robot_poses = match &args.robot_poses {
        None => None,
        Some(path) => {
            let unit = crate::config::unit("pose-unit", args.pose_unit.as_deref())?
                .unwrap_or(LengthUnit::Metre);
            let text = cellscan_io::read_text_file(path)?;
            match RobotPoses::parse(&text, args.pose_convention.as_deref(), unit) {
                Ok(p) => Some(p),
                Err((line, reason)) => bad_input!("{}: line {line}: {reason}", path.display()),
            }
        }
    };
    let rig = match (&args.hand_eye, args.camera_poses) {
        (Some(path), _) => {
            let pose = cellscan_io::read_pose_file(path)
                .with_context(|| format!("--hand-eye {}", path.display()))?
                .in_metres(LengthUnit::Metre);
            Some(if args.eye_to_hand {
                Rig::EyeToHand(pose)
            } else {
                Rig::EyeInHand(pose)
            })
        }
        (None, true) => Some(Rig::CameraPoses),
        (None, false) => None,
    };
    if robot_poses.is_some() && rig.is_none() {
        bad_input!(
            "--robot-poses needs --hand-eye POSE.json (flange_from_camera; base_from_camera with --eye-to-hand) or --camera-poses"
        );
    }
    let opts = ExtractOptions {
        every: args.every,
        frames: args
            .frames
            .as_deref()
            .map(frames_range)
            .transpose()?
            .unwrap_or((0, None)),
        clouds: args.clouds,
        align: match args.align {
            None => Align::None,
            Some(AlignArg::Color) => Align::Color,
            Some(AlignArg::Depth) => Align::Depth,
        },
        time: match args.time {
            TimeArg::Header => TimeSource::Header,
            TimeArg::Bag => TimeSource::Bag,
            TimeArg::System => TimeSource::System,
        },
        sync_tolerance_s: duration_s("sync-tolerance", &args.sync_tolerance)?,
        robot_poses,
        pose_tolerance_s: duration_s("pose-tolerance", &args.pose_tolerance)?,
        rig,
        ..ExtractOptions::default()
    };
    let start = Instant::now();
    let mut rec = Recording::open(&args.file)?;
    let report = extract(&mut rec, &args.output, &opts)?;
    let seconds = start.elapsed().as_secs_f64();
    for s in &report.skipped {
        eprintln!(
            "skipped frame {} (seq {}, t = {:.3} s): {}",
            s.index, s.seq, s.time_s, s.reason
        );
    }
    if !args.json {
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
    }
    if args.json {
        return print_json(&json!({
            "views": report.frames.len(), "skipped": report.skipped.iter().map(|s| json!({"index": s.index, "seq": s.seq, "time_s": s.time_s, "reason": s.reason})).collect::<Vec<_>>(),
            "view_set": report.view_set.display().to_string(), "warnings": report.warnings, "seconds": seconds,
            "mb_per_s": rec.bag().file_len() as f64 / 1e6 / seconds.max(1e-9),
        }));
    }
    if !args.quiet {
        emit(&format!(
            "{} views written to {} ({} skipped) in {:.2} s; view set: {}\n",
            report.frames.len(),
            args.output.display(),
            report.skipped.len(),
            seconds,
            report.view_set.display()
        ))?;
    }
    Ok(())
}
