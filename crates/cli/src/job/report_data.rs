//! The report stage: `report.json` gathered from the other stages' JSON outputs, then
//! `cellscan report` turns it and the files it names into `report.html`.
//!
//! Each stage's summary is its verb's JSON output, which the report flattens into rows and a table.

use super::file::Job;
use super::plan::stage_dir;
use super::runner::StageOutcome;
use super::stage::Stage;
use anyhow::Result;
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;

/// The file the demo writes with each stage's error against ground truth; shown first when present.
pub const TRUTH_CHECK: &str = "truth_check.json";

/// Summaries bigger than this keep only their top-level numbers and words (a paint path's waypoints
/// belong in the 3D view, not in a table).
const MAX_SUMMARY_BYTES: usize = 256 * 1024;

fn read_json(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// The part of a stage's JSON output worth a table: all of it, or its scalars and small objects.
fn summary_of(v: Value) -> Value {
    if v.to_string().len() <= MAX_SUMMARY_BYTES {
        return v;
    }
    let Value::Object(map) = v else {
        return Value::Null;
    };
    let small = map
        .into_iter()
        .filter(|(_, x)| !x.is_array() && x.to_string().len() <= 4096)
        .collect();
    Value::Object(small)
}

/// Writes `report.json` and plans `cellscan report`.
///
/// # Errors
/// `report.json` cannot be written.
pub fn plan_report(job: &Job, done: &[StageOutcome]) -> Result<Stage> {
    let mut stages = Vec::new();
    if let Some(truth) = read_json(&job.output.join(TRUTH_CHECK)) {
        let met = truth
            .get("goals")
            .and_then(Value::as_array)
            .is_some_and(|g| g.iter().all(|x| x["met"] == true));
        let status = if met { "ok" } else { "warn" };
        stages.push(json!({"name": "ground truth", "status": status, "summary": truth}));
    }
    for outcome in done {
        let summary = outcome
            .outputs
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .filter_map(|p| read_json(p))
            .next_back()
            .map(summary_of);
        // No wall times and no "ran" / "up to date" here: a resumed job's report is the same
        // bytes as an uninterrupted one's (the times are in cellscan.log).
        let files: Vec<String> = outcome
            .outputs
            .iter()
            .map(|p| {
                p.strip_prefix(&job.output)
                    .unwrap_or(p)
                    .to_string_lossy()
                    .replace('\\', "/")
            })
            .collect();
        stages.push(json!({
            "name": outcome.name,
            "status": "ok",
            "rows": [["outputs", files.join(", ")]],
            "summary": summary,
        }));
    }
    let mut layers = Vec::new();
    let model = stage_dir(job, "reconstruct").join("model.ply");
    if model.is_file() {
        layers.push(json!({"name": "fused model", "kind": "cloud", "file": "reconstruct/model.ply", "color": "normal"}));
    }
    let paint = stage_dir(job, "paint");
    if paint.join("thickness.ply").is_file() {
        layers.push(json!({"name": "film thickness", "kind": "cloud", "file": "paint/thickness.ply", "color": "thickness"}));
    }
    if paint.join("path.json").is_file() {
        layers.push(json!({"name": "paint path", "kind": "path", "file": "paint/path.json"}));
    }
    let title = job.file.file_stem().map_or("cellscan job".into(), |s| {
        format!("cellscan job {}", s.to_string_lossy())
    });
    let report = json!({"title": title, "stages": stages, "layers": layers});
    let file = job.output.join("report.json");
    let text = serde_json::to_string_pretty(&report)?;
    cellscan_io::write_atomic(&file, |w| w.write_all(text.as_bytes()))?;
    let html = job.output.join("report.html");
    let out = |p: &Path| p.to_string_lossy().into_owned();
    Ok(Stage {
        name: "report",
        commands: vec![vec![
            "report".into(),
            out(&job.output),
            "-o".into(),
            out(&html),
        ]],
        inputs: vec![file],
        outputs: vec![html],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn big_summaries_keep_their_small_fields() {
        let small = json!({"method": "shah", "views": [{"name": "a"}]});
        assert_eq!(summary_of(small.clone()), small);
        let waypoints: Vec<Value> = (0..20000).map(|i| json!({"position": [i, 0, 0]})).collect();
        let big = json!({"passes": [waypoints], "thickness": {"mean": 50.0}, "points": 3});
        assert_eq!(
            summary_of(big),
            json!({"thickness": {"mean": 50.0}, "points": 3})
        );
    }
}
