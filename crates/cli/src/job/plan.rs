//! From a job file to each stage's verb command lines. A stage is planned only when the stages
//! before it have run, because it may read their outputs (the hand-eye answer, the fused model).
//!
//! The output folder:
//! ```text
//! handeye/handeye.json                 filter/<view>.ply
//! reconstruct/model.ply, poses.json, report.json (and viewset.json when earlier stages changed it)
//! calibrate/calib.json, calib.md (and the moved off-line program)
//! paint/path.json, thickness.ply (and the robot program)
//! report.json, report.html, cellscan.log, .cellscan/<stage>.json (what each finished stage ran)
//! ```

use super::derived_views::ViewSetTree;
use super::file::Job;
use super::stage::Stage;
use crate::exit::BadInput;
use anyhow::{Context, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The stages, in the order they run.
pub const STAGES: [&str; 6] = [
    "handeye",
    "filter",
    "reconstruct",
    "calibrate",
    "paint",
    "report",
];

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Where stage `name` writes.
pub fn stage_dir(job: &Job, name: &str) -> PathBuf {
    job.output.join(name)
}

/// The hand-eye stage's answer: (`flange_from_camera` or `base_from_camera`, the matrix, its unit).
///
/// # Errors
/// The file is missing or does not hold the transform.
pub fn hand_eye_answer(file: &Path) -> Result<(&'static str, Value, String)> {
    let text = cellscan_io::read_text_file(file)?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", file.display()))?;
    let unit = v
        .get("unit")
        .and_then(Value::as_str)
        .unwrap_or("m")
        .to_string();
    for key in ["flange_from_camera", "base_from_camera"] {
        let found = v
            .get("result")
            .and_then(|r| r.get(key))
            .or_else(|| v.get(key))
            .and_then(|p| p.get("matrix"));
        if let Some(m) = found {
            return Ok((key, m.clone(), unit));
        }
    }
    anyhow::bail!(
        "{}: holds no flange_from_camera or base_from_camera",
        file.display()
    )
}

/// Plans stage `name`, or `None` when the job does not ask for it.
///
/// # Errors
/// An earlier stage's output cannot be read, or the derived view set cannot be written.
pub fn plan(job: &Job, name: &str) -> Result<Option<Stage>> {
    Ok(match name {
        "handeye" => job.handeye.as_ref().map(|h| {
            let out = stage_dir(job, "handeye").join("handeye.json");
            let mut cmd = vec!["handeye".into(), s(&h.stations), "-o".into(), s(&out)];
            if h.mount.as_deref() == Some("eye-to-hand") {
                cmd.push("--eye-to-hand".into());
            }
            if let Some(m) = &h.method {
                cmd.extend(["--method".into(), m.clone()]);
            }
            cmd.extend(h.args.iter().cloned());
            Stage {
                name: "handeye",
                commands: vec![cmd],
                inputs: vec![h.stations.clone()],
                outputs: vec![out],
            }
        }),
        "filter" => match (&job.filter, &job.reconstruct) {
            (Some(f), Some(r)) => Some(plan_filter(job, &f.steps, &r.views)?),
            _ => None,
        },
        "reconstruct" => match &job.reconstruct {
            Some(r) => Some(plan_reconstruct(job, &r.views, &r.args)?),
            None => None,
        },
        "calibrate" => job.calibrate.as_ref().map(|c| {
            let dir = stage_dir(job, "calibrate");
            let (json, md) = (dir.join("calib.json"), dir.join("calib.md"));
            let mut cmd = vec!["calibrate".into(), "--cad".into(), s(&c.cad)];
            if let Some(u) = &c.cad_unit {
                cmd.extend(["--cad-unit".into(), u.clone()]);
            }
            cmd.extend(["--scan".into(), s(&c.scan)]);
            if let Some(u) = &c.scan_unit {
                cmd.extend(["--scan-unit".into(), u.clone()]);
            }
            let mut inputs = vec![c.cad.clone(), c.scan.clone()];
            if let Some(p) = &c.init {
                cmd.extend(["--init".into(), s(p)]);
                inputs.push(p.clone());
            } else if let Some(p) = &c.pairs {
                cmd.extend(["--pairs".into(), s(p)]);
                inputs.push(p.clone());
            } else if c.start.as_deref().unwrap_or("global") == "global" {
                cmd.push("--global".into());
            }
            cmd.extend(["-o".into(), s(&json), "--report".into(), s(&md)]);
            let mut outputs = vec![json, md];
            if let Some(p) = &c.program {
                let name = p
                    .file_name()
                    .map_or("program".into(), |n| n.to_string_lossy());
                let moved = dir.join(format!("real_{name}"));
                cmd.extend(["--program".into(), s(p), "--program-out".into(), s(&moved)]);
                inputs.push(p.clone());
                outputs.push(moved);
            }
            cmd.extend(c.args.iter().cloned());
            Stage {
                name: "calibrate",
                commands: vec![cmd],
                inputs,
                outputs,
            }
        }),
        "paint" => job.paint.as_ref().map(|p| {
            let dir = stage_dir(job, "paint");
            let model = p
                .model
                .clone()
                .unwrap_or_else(|| stage_dir(job, "reconstruct").join("model.ply"));
            let (path, thickness) = (dir.join("path.json"), dir.join("thickness.ply"));
            let mut cmd = vec!["paint".into(), s(&model)];
            let flags = [
                ("--spray-width", &p.spray_width),
                ("--overlap", &p.overlap),
                ("--standoff", &p.standoff),
                ("--speed", &p.speed),
                ("--direction", &p.direction),
            ];
            for (flag, value) in flags {
                if let Some(v) = value {
                    cmd.extend([flag.into(), v.clone()]);
                }
            }
            if let Some(t) = p.target_thickness {
                cmd.extend(["--target-thickness".into(), t.to_string()]);
            }
            let mut inputs = vec![model];
            let mut outputs = vec![path.clone(), thickness.clone()];
            if let Some(robot) = &p.robot {
                let program = dir.join(format!("program.{}", program_extension(robot)));
                cmd.extend([
                    "--robot".into(),
                    robot.clone(),
                    "--program".into(),
                    s(&program),
                ]);
                outputs.push(program);
            }
            if let Some(b) = &p.base_from_model {
                cmd.extend(["--base-from-model".into(), s(b)]);
                inputs.push(b.clone());
            }
            cmd.extend(["--thickness".into(), s(&thickness), "-o".into(), s(&path)]);
            cmd.extend(p.args.iter().cloned());
            Stage {
                name: "paint",
                commands: vec![cmd],
                inputs,
                outputs,
            }
        }),
        _ => None,
    })
}

/// The file extension of a robot dialect's program.
fn program_extension(robot: &str) -> &'static str {
    match robot {
        "dobot" => "lua",
        "ur" => "script",
        "kuka" => "src",
        "abb" => "mod",
        _ => "csv",
    }
}

/// One `cellscan filter` per view (after `depth2cloud` for depth-image views).
fn plan_filter(job: &Job, steps: &[String], views: &Path) -> Result<Stage> {
    let tree = ViewSetTree::load(views)?;
    let dir = stage_dir(job, "filter");
    let (mut commands, mut outputs) = (Vec::new(), Vec::new());
    for (i, view) in tree.views().iter().enumerate() {
        let out = dir.join(format!("{}.ply", tree.view_stem(i)));
        let field = |k: &str| view.get(k).and_then(Value::as_str).map(str::to_string);
        let input = if let Some(cloud) = field("cloud") {
            cloud
        } else if let (Some(depth), Some(intrinsics)) = (field("depth"), field("intrinsics")) {
            let raw = dir.join(format!("{}_raw.ply", tree.view_stem(i)));
            let mut cmd = vec!["depth2cloud".into(), "--depth".into(), depth];
            cmd.extend(["--intrinsics".into(), intrinsics]);
            if let Some(c) = field("color") {
                cmd.extend(["--color".into(), c]);
            }
            cmd.extend(["-o".into(), s(&raw)]);
            commands.push(cmd);
            s(&raw)
        } else {
            return Err(BadInput(format!(
                "{}: views[{i}] has neither `cloud` nor `depth` + `intrinsics` to filter",
                views.display()
            ))
            .into());
        };
        let mut cmd = vec!["filter".into(), input, "-o".into(), s(&out)];
        cmd.extend(steps.iter().cloned());
        commands.push(cmd);
        outputs.push(out);
    }
    Ok(Stage {
        name: "filter",
        commands,
        inputs: vec![views.to_path_buf()],
        outputs,
    })
}

/// `cellscan reconstruct` on the user's view set, or on a copy that carries the hand-eye stage's
/// answer and the filter stage's clouds.
fn plan_reconstruct(job: &Job, views: &Path, args: &[String]) -> Result<Stage> {
    let dir = stage_dir(job, "reconstruct");
    let mut set = views.to_path_buf();
    let mut tree = ViewSetTree::load(views)?;
    let mut changed = false;
    if job.handeye.is_some() {
        let (key, matrix, unit) = hand_eye_answer(&stage_dir(job, "handeye").join("handeye.json"))?;
        tree.set_hand_eye(key, &matrix, &unit);
        changed = true;
    }
    if job.filter.is_some() {
        for i in 0..tree.views().len() {
            let cloud = stage_dir(job, "filter").join(format!("{}.ply", tree.view_stem(i)));
            let cloud = std::path::absolute(&cloud).unwrap_or(cloud);
            tree.set_cloud(i, &cloud);
        }
        changed = true;
    }
    if changed {
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        set = dir.join("viewset.json");
        tree.write(&set)?;
    }
    let (model, poses, report) = (
        dir.join("model.ply"),
        dir.join("poses.json"),
        dir.join("report.json"),
    );
    let mut cmd = vec!["reconstruct".into(), s(&set), "-o".into(), s(&model)];
    cmd.extend(["--poses".into(), s(&poses), "--report".into(), s(&report)]);
    cmd.extend(args.iter().cloned());
    Ok(Stage {
        name: "reconstruct",
        commands: vec![cmd],
        inputs: vec![set],
        outputs: vec![model, poses, report],
    })
}
