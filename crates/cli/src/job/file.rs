//! The job file of `cellscan run`: one TOML file that names every input and setting of the whole job.
//!
//! ```toml
//! # Paths are relative to this file. Every section but [reconstruct] or [paint] is optional.
//! output = "out"                       # the job's output folder (default: "<job file stem>_out")
//!
//! [handeye]                            # solve the camera's place on the flange first
//! stations = "pairs.json"              # base_from_flange + camera_from_target per station (or OpenCV YAML)
//! mount = "eye-in-hand"                # or "eye-to-hand"
//! method = "all"                       # optional: tsai|park|horaud|andreff|daniilidis|shah|all
//!
//! [filter]                             # optional cell-specific cleaning of every view, `cellscan filter` steps
//! steps = ["--crop-range", "0.1m,1.5m", "--remove-plane", "3mm"]
//!
//! [reconstruct]
//! views = "viewset.json"               # the view set (its format: `cellscan reconstruct --help`)
//! args = ["--method", "cellscan"]      # optional extra flags of `cellscan reconstruct`
//!
//! [calibrate]                          # the cell against its CAD
//! cad = "cell.stl"
//! cad_unit = "mm"
//! scan = "scan.ply"
//! start = "global"                     # or init = "guess.json", or pairs = "pairs.json"
//! program = "offline.json"             # optional: an off-line program to move into the real frame
//!
//! [paint]                              # a spray path on the reconstructed model (or `model = "file"`)
//! spray_width = "150mm"
//! overlap = "auto"
//! standoff = "200mm"
//! speed = "300mm/s"
//! target_thickness = 50                # micrometres
//! robot = "dobot"                      # dobot|ur|kuka|abb|csv: also write the robot program
//!
//! [report]
//! enabled = true                       # the HTML report (default true)
//! ```
//!
//! Each stage's `args` list is passed to its verb as extra flags, so every flag of the verb is
//! available from the job file.

use crate::exit::BadInput;
use anyhow::Result;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A parsed job file, its paths resolved against the file's folder.
#[derive(Debug, Clone)]
pub struct Job {
    /// The job file.
    pub file: PathBuf,
    /// The output folder.
    pub output: PathBuf,
    /// Hand-eye calibration.
    pub handeye: Option<HandeyeStage>,
    /// Per-view cleaning before the reconstruction.
    pub filter: Option<FilterStage>,
    /// Multi-view reconstruction.
    pub reconstruct: Option<ReconstructStage>,
    /// Cell calibration against CAD.
    pub calibrate: Option<CalibrateStage>,
    /// Paint path, film simulation and robot program.
    pub paint: Option<PaintStage>,
    /// Write the HTML report.
    pub report: bool,
}

/// `[handeye]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandeyeStage {
    /// The stations file.
    pub stations: PathBuf,
    /// `eye-in-hand` (default) or `eye-to-hand`.
    #[serde(default)]
    pub mount: Option<String>,
    /// The solver.
    #[serde(default)]
    pub method: Option<String>,
    /// Extra flags.
    #[serde(default)]
    pub args: Vec<String>,
}

/// `[filter]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterStage {
    /// The `cellscan filter` steps, in order.
    pub steps: Vec<String>,
}

/// `[reconstruct]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReconstructStage {
    /// The view-set file.
    pub views: PathBuf,
    /// Extra flags.
    #[serde(default)]
    pub args: Vec<String>,
}

/// `[calibrate]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateStage {
    /// The cell's CAD mesh.
    pub cad: PathBuf,
    /// Its unit.
    #[serde(default)]
    pub cad_unit: Option<String>,
    /// The laser scan of the cell.
    pub scan: PathBuf,
    /// The scan's unit.
    #[serde(default)]
    pub scan_unit: Option<String>,
    /// `global` for global registration; otherwise `init` or `pairs`.
    #[serde(default)]
    pub start: Option<String>,
    /// A starting `scan_from_cad` pose file.
    #[serde(default)]
    pub init: Option<PathBuf>,
    /// Picked point pairs.
    #[serde(default)]
    pub pairs: Option<PathBuf>,
    /// An off-line program (poses in the CAD frame) to move into the real frame.
    #[serde(default)]
    pub program: Option<PathBuf>,
    /// Extra flags.
    #[serde(default)]
    pub args: Vec<String>,
}

/// `[paint]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaintStage {
    /// The model to paint; default: the reconstruction's model.
    #[serde(default)]
    pub model: Option<PathBuf>,
    /// Spray width (`"150mm"`).
    #[serde(default)]
    pub spray_width: Option<String>,
    /// Overlap fraction or `auto`.
    #[serde(default)]
    pub overlap: Option<String>,
    /// Standoff (`"200mm"`).
    #[serde(default)]
    pub standoff: Option<String>,
    /// Tool speed (`"300mm/s"`).
    #[serde(default)]
    pub speed: Option<String>,
    /// Sweep direction (`x`, `y`, `z`, `auto` or `vx,vy,vz`).
    #[serde(default)]
    pub direction: Option<String>,
    /// Target film thickness, micrometres.
    #[serde(default)]
    pub target_thickness: Option<f64>,
    /// Robot dialect of the program to write.
    #[serde(default)]
    pub robot: Option<String>,
    /// `base_from_model` pose file for the program.
    #[serde(default)]
    pub base_from_model: Option<PathBuf>,
    /// Extra flags.
    #[serde(default)]
    pub args: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJob {
    output: Option<PathBuf>,
    handeye: Option<HandeyeStage>,
    filter: Option<FilterStage>,
    reconstruct: Option<ReconstructStage>,
    calibrate: Option<CalibrateStage>,
    paint: Option<PaintStage>,
    report: Option<RawReport>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReport {
    enabled: Option<bool>,
}

impl Job {
    /// Reads and checks a job file.
    ///
    /// # Errors
    /// A file that cannot be read, TOML that does not parse (with its line), an unknown key, a
    /// stage whose input file does not exist, or a job with nothing to do: all bad input.
    pub fn load(file: &Path) -> Result<Self> {
        let text = cellscan_io::read_text_file(file)?;
        Self::parse(&text, file)
    }

    /// Parses and checks job-file text; `file` names it in errors and anchors its relative paths.
    ///
    /// # Errors
    /// As [`Job::load`], without the read error.
    pub fn parse(text: &str, file: &Path) -> Result<Self> {
        let raw: RawJob = toml::from_str(text)
            .map_err(|e| BadInput(format!("{}: {}", file.display(), e.to_string().trim_end())))?;
        let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let at = |p: &Path| dir.join(p);
        let stem = file
            .file_stem()
            .map_or("job".into(), |s| s.to_string_lossy());
        let mut job = Self {
            file: file.to_path_buf(),
            output: at(&raw.output.unwrap_or_else(|| format!("{stem}_out").into())),
            handeye: raw.handeye.map(|mut s| {
                s.stations = at(&s.stations);
                s
            }),
            filter: raw.filter,
            reconstruct: raw.reconstruct.map(|mut s| {
                s.views = at(&s.views);
                s
            }),
            calibrate: raw.calibrate.map(|mut s| {
                s.cad = at(&s.cad);
                s.scan = at(&s.scan);
                s.init = s.init.map(|p| at(&p));
                s.pairs = s.pairs.map(|p| at(&p));
                s.program = s.program.map(|p| at(&p));
                s
            }),
            paint: raw.paint.map(|mut s| {
                s.model = s.model.map(|p| at(&p));
                s.base_from_model = s.base_from_model.map(|p| at(&p));
                s
            }),
            report: raw.report.and_then(|r| r.enabled).unwrap_or(true),
        };
        job.check(file)?;
        Ok(job)
    }

    fn check(&mut self, file: &Path) -> Result<()> {
        let mut inputs: Vec<(&str, &Path)> = Vec::new();
        if let Some(s) = &self.handeye {
            inputs.push(("handeye.stations", &s.stations));
        }
        if let Some(s) = &self.reconstruct {
            inputs.push(("reconstruct.views", &s.views));
        }
        if let Some(s) = &self.calibrate {
            inputs.push(("calibrate.cad", &s.cad));
            inputs.push(("calibrate.scan", &s.scan));
            for (key, p) in [
                ("calibrate.init", &s.init),
                ("calibrate.pairs", &s.pairs),
                ("calibrate.program", &s.program),
            ] {
                if let Some(p) = p {
                    inputs.push((key, p));
                }
            }
        }
        if let Some(s) = &self.paint {
            if let Some(m) = &s.model {
                inputs.push(("paint.model", m));
            }
            if let Some(b) = &s.base_from_model {
                inputs.push(("paint.base_from_model", b));
            }
        }
        for (key, path) in inputs {
            if !path.is_file() {
                return Err(BadInput(format!(
                    "{}: `{key}`: {} does not exist",
                    file.display(),
                    path.display()
                ))
                .into());
            }
        }
        if self.filter.is_some() && self.reconstruct.is_none() {
            return Err(BadInput(format!(
                "{}: [filter] cleans the views of [reconstruct], which is missing",
                file.display()
            ))
            .into());
        }
        if let Some(p) = &self.paint
            && p.model.is_none()
            && self.reconstruct.is_none()
        {
            return Err(BadInput(format!(
                "{}: [paint] needs `model = \"FILE\"` or a [reconstruct] section to paint its model",
                file.display()
            ))
            .into());
        }
        if self.handeye.is_none()
            && self.reconstruct.is_none()
            && self.calibrate.is_none()
            && self.paint.is_none()
        {
            return Err(BadInput(format!(
                "{}: no stage to run (give [handeye], [reconstruct], [calibrate] or [paint])",
                file.display()
            ))
            .into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn paths_are_relative_to_the_job_file() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "views.json", "{}");
        let file = write(
            dir.path(),
            "job.toml",
            "[reconstruct]\nviews = \"views.json\"\n",
        );
        let job = Job::load(&file).unwrap();
        assert_eq!(
            job.reconstruct.unwrap().views,
            dir.path().join("views.json")
        );
        assert_eq!(job.output, dir.path().join("job_out"));
        assert!(job.report);
    }

    #[test]
    fn a_missing_input_names_its_key() {
        let dir = tempfile::tempdir().unwrap();
        let file = write(
            dir.path(),
            "job.toml",
            "[reconstruct]\nviews = \"nope.json\"\n",
        );
        let err = Job::load(&file).unwrap_err().to_string();
        assert!(err.contains("reconstruct.views"), "{err}");
        assert!(err.contains("nope.json"), "{err}");
    }

    #[test]
    fn unknown_keys_and_empty_jobs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = write(
            dir.path(),
            "a.toml",
            "[paint]\nspray = 1\nmodel = \"m.ply\"\n",
        );
        let err = Job::load(&file).unwrap_err().to_string();
        assert!(err.contains("spray"), "{err}");
        let file = write(dir.path(), "b.toml", "output = \"o\"\n");
        let err = Job::load(&file).unwrap_err().to_string();
        assert!(err.contains("no stage"), "{err}");
        let file = write(dir.path(), "c.toml", "[paint]\nstandoff = \"0.2m\"\n");
        let err = Job::load(&file).unwrap_err().to_string();
        assert!(err.contains("model"), "{err}");
    }
}
