//! `report.json` of a job folder (schema in the crate docs) and the report rebuilt from it.

use crate::stage::format_value;
use crate::{ColorMap, Coloring, Error, Layer, RenderParams, Report, Stage, Status, Table};
use cellscan_geom::Vec3;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Component, Path, PathBuf};

/// The whole `report.json`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobReport {
    /// Page title (default `cellscan job`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Stage results in order.
    #[serde(default)]
    pub stages: Vec<StageEntry>,
    /// Layers of the 3D view and the renders.
    #[serde(default)]
    pub layers: Vec<LayerEntry>,
    /// PNG files shown as they are.
    #[serde(default)]
    pub images: Vec<ImageEntry>,
    /// Renders to make; `None`: one oblique render per cloud layer with every path over it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub renders: Option<Vec<RenderEntry>>,
}

/// One stage in `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageEntry {
    /// Stage name.
    pub name: String,
    /// `ok`, `warn`, `failed` or `skipped`.
    pub status: Status,
    /// `[key, value]` rows; a value may be any JSON scalar.
    #[serde(default)]
    pub rows: Vec<(String, Value)>,
    /// A detail table; cells may be any JSON scalar.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableEntry>,
    /// Any JSON object, flattened after `rows` ([`Stage::from_json`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<Value>,
}

/// A table in `report.json`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableEntry {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows of cells.
    #[serde(default)]
    pub rows: Vec<Vec<Value>>,
}

/// What a layer file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LayerKind {
    /// A cloud file ([`cellscan_io::read_cloud`]).
    Cloud,
    /// A paint path file ([`crate::PathFile`]).
    Path,
}

/// How a cloud layer of `report.json` is colored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorSpec {
    /// Normal direction as RGB.
    Normal,
    /// The file's colors.
    Rgb,
    /// The file's intensity is the film thickness in µm (as `cellscan paint --thickness` writes).
    Thickness,
    /// The file's intensity on viridis.
    Intensity,
    /// z on viridis.
    Height,
    /// One blue-gray color.
    Uniform,
}

/// One layer in `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerEntry {
    /// Layer name.
    pub name: String,
    /// `cloud` or `path`.
    pub kind: LayerKind,
    /// File name relative to the job folder.
    pub file: String,
    /// Coloring of a cloud layer (see the crate docs for the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<ColorSpec>,
}

/// A PNG file in `report.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageEntry {
    /// Caption.
    pub name: String,
    /// File name relative to the job folder.
    pub file: String,
}

/// A render to make, in `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderEntry {
    /// Caption.
    pub name: String,
    /// Direction the camera looks along (default the oblique `(-1, 1, -0.9)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<[f64; 3]>,
    /// World direction shown upwards (default +z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<[f64; 3]>,
    /// Layer names drawn (default all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<String>>,
    /// Size in pixels (default 960 x 720).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[u32; 2]>,
}

impl JobReport {
    /// Reads `path` (a `report.json`).
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Json`] naming the file (serde's line and column).
    pub fn read(path: &Path) -> Result<Self, Error> {
        let text = cellscan_io::read_text_file(path)?;
        serde_json::from_str(&text).map_err(|e| Error::Json {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Writes this as pretty JSON to `path`, whole or not at all.
    ///
    /// # Errors
    /// [`Error::File`] when it cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Json {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        cellscan_io::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
        Ok(())
    }
}

impl Report {
    /// Rebuilds a job's report from `dir/report.json` and the files it names.
    ///
    /// # Errors
    /// Reading `report.json` or a named file ([`Error::Io`], [`Error::Json`], [`Error::File`]), a
    /// file name leaving `dir` ([`Error::OutsideJob`]), a coloring the cloud cannot take
    /// ([`Error::Layer`]) and render errors.
    pub fn from_job_dir(dir: &Path) -> Result<Self, Error> {
        let json_path = dir.join("report.json");
        let job = JobReport::read(&json_path)?;
        Self::from_job(dir, &json_path, &job)
    }

    /// Builds the report of `job`, whose file names are relative to `dir`; `json_path` names
    /// `report.json` in errors.
    ///
    /// # Errors
    /// As [`Report::from_job_dir`].
    pub fn from_job(dir: &Path, json_path: &Path, job: &JobReport) -> Result<Self, Error> {
        let mut report = Report::new(
            job.title
                .clone()
                .unwrap_or_else(|| "cellscan job".to_owned()),
        );
        for s in &job.stages {
            report.push_stage(stage_of(s));
        }
        let resolve = |name: &str| inside(dir, json_path, name);
        for l in &job.layers {
            let file = resolve(&l.file)?;
            match l.kind {
                LayerKind::Cloud => {
                    let cloud =
                        cellscan_io::read_cloud(&file, &cellscan_io::ReadOptions::default())?;
                    let spec = l.color.unwrap_or(if cloud.colors.is_some() {
                        ColorSpec::Rgb
                    } else if cloud.normals.is_some() {
                        ColorSpec::Normal
                    } else {
                        ColorSpec::Height
                    });
                    report.add_cloud_layer(&l.name, &cloud, &coloring(spec))?;
                }
                LayerKind::Path => {
                    let path = crate::read_path_file(&file)?;
                    report.add_path_layer(&l.name, &path.to_passes());
                }
            }
        }
        for img in &job.images {
            let file = resolve(&img.file)?;
            let png = std::fs::read(&file).map_err(|e| Error::io(&file, e))?;
            report.add_image(&img.name, png).map_err(|e| match e {
                Error::Png(m) => Error::Png(format!("{}: {m}", file.display())),
                other => other,
            })?;
        }
        let renders = job
            .renders
            .clone()
            .unwrap_or_else(|| default_renders(&report));
        for r in &renders {
            let defaults = RenderParams::default();
            let [width, height] = r.size.unwrap_or([defaults.width, defaults.height]);
            let params = RenderParams {
                width,
                height,
                view_dir: r.view.map_or(defaults.view_dir, Vec3::from),
                up: r.up.map_or(defaults.up, Vec3::from),
                ..defaults
            };
            let names: Vec<&str> = r.layers.iter().flatten().map(String::as_str).collect();
            let png = report.render_png(&names, &params)?;
            report.add_image(&r.name, png)?;
        }
        Ok(report)
    }
}

fn stage_of(s: &StageEntry) -> Stage {
    let mut stage = match &s.summary {
        Some(v) => Stage::from_json(s.name.clone(), s.status, v),
        None => Stage::new(s.name.clone(), s.status),
    };
    let mut rows: Vec<(String, String)> = s
        .rows
        .iter()
        .map(|(k, v)| (k.clone(), format_value(v)))
        .collect();
    rows.append(&mut stage.rows);
    stage.rows = rows;
    if let Some(t) = &s.table {
        stage.table = Some(Table {
            header: t.header.clone(),
            rows: t
                .rows
                .iter()
                .map(|r| r.iter().map(format_value).collect())
                .collect(),
        });
    }
    stage
}

fn coloring(spec: ColorSpec) -> Coloring {
    match spec {
        ColorSpec::Normal => Coloring::Normal,
        ColorSpec::Rgb => Coloring::Rgb,
        ColorSpec::Thickness => Coloring::thickness_um_from_intensities(),
        ColorSpec::Intensity => Coloring::intensity(),
        ColorSpec::Height => Coloring::Height(ColorMap::Viridis),
        ColorSpec::Uniform => Coloring::Uniform([110, 130, 170]),
    }
}

/// One oblique render per cloud layer with every path layer; the paths alone when there is no cloud.
fn default_renders(report: &Report) -> Vec<RenderEntry> {
    let paths: Vec<String> = report
        .layers
        .iter()
        .filter(|l| matches!(l, Layer::Path(_)))
        .map(|l| l.name().to_owned())
        .collect();
    let clouds = report
        .layers
        .iter()
        .filter(|l| matches!(l, Layer::Cloud(_)));
    let mut renders: Vec<RenderEntry> = clouds
        .map(|c| RenderEntry {
            name: c.name().to_owned(),
            view: None,
            up: None,
            layers: Some(
                std::iter::once(c.name().to_owned())
                    .chain(paths.iter().cloned())
                    .collect(),
            ),
            size: None,
        })
        .collect();
    if renders.is_empty() && !paths.is_empty() {
        renders.push(RenderEntry {
            name: "paths".to_owned(),
            view: None,
            up: None,
            layers: None,
            size: None,
        });
    }
    renders
}

/// `dir/name` when `name` is relative and has no `..` (or root) component.
fn inside(dir: &Path, json_path: &Path, name: &str) -> Result<PathBuf, Error> {
    let rel = Path::new(name);
    let ok = !name.is_empty()
        && rel
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if ok {
        Ok(dir.join(rel))
    } else {
        Err(Error::OutsideJob {
            path: json_path.to_path_buf(),
            name: name.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn stage_entry_rows_table_and_summary() {
        let entry: StageEntry = serde_json::from_value(json!({
            "name": "calibration", "status": "ok",
            "rows": [["corners", 4], ["rms", "0.3 mm"]],
            "table": {"header": ["corner", "before (mm)"], "rows": [[0, 2.5], [1, null]]},
            "summary": {"iterations": 7}
        }))
        .unwrap();
        let stage = stage_of(&entry);
        assert_eq!(stage.rows[0], ("corners".to_owned(), "4".to_owned()));
        assert_eq!(stage.rows[2], ("iterations".to_owned(), "7".to_owned()));
        assert_eq!(stage.table.unwrap().rows[1], ["1", "—"]);
        let bad = serde_json::from_value::<StageEntry>(json!({"name": "x", "status": "great"}));
        assert!(bad.is_err());
    }

    #[test]
    fn names_must_stay_inside_the_job() {
        let (d, j) = (Path::new("/job"), Path::new("/job/report.json"));
        assert_eq!(
            inside(d, j, "views/a.ply").unwrap(),
            Path::new("/job/views/a.ply")
        );
        for bad in ["../x.ply", "/etc/passwd", "", "a/../../b"] {
            assert!(
                matches!(inside(d, j, bad), Err(Error::OutsideJob { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn round_trip_and_unknown_fields() {
        let job = JobReport {
            title: Some("t".to_owned()),
            layers: vec![LayerEntry {
                name: "m".to_owned(),
                kind: LayerKind::Cloud,
                file: "m.ply".to_owned(),
                color: Some(ColorSpec::Thickness),
            }],
            ..JobReport::default()
        };
        let text = serde_json::to_string(&job).unwrap();
        assert!(text.contains("\"kind\":\"cloud\"") && text.contains("\"color\":\"thickness\""));
        assert_eq!(serde_json::from_str::<JobReport>(&text).unwrap(), job);
        assert!(serde_json::from_str::<JobReport>(r#"{"titel": "x"}"#).is_err());
    }
}
