//! Reading a view-set file (JSON or TOML; the format is in the crate README).
//!
//! Paths are relative to the file. Lengths are bare numbers in the file's `unit` or strings with a
//! suffix (`"2mm"`). A pose is an inline pose object in any form of `cellscan_geom::parse_pose`
//! (matrix, translation + quaternion, `xyzrpy` + vendor convention) or the path of a pose file; a pose
//! without its own `"unit"` is in the file's unit.

use crate::{Error, Preprocess, Rig, ViewSet, ViewSource, ViewSpec};
use cellscan_geom::{Iso3, LengthUnit, parse_length, parse_pose};
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSet {
    unit: Option<String>,
    mount: Option<String>,
    intrinsics: Option<String>,
    // Written by `cellscan simulate` for other verbs (a description, the CAD, the laser scans): ignored.
    #[serde(rename = "scene")]
    _scene: Option<Value>,
    #[serde(rename = "frame")]
    _frame: Option<Value>,
    #[serde(rename = "cad")]
    _cad: Option<Value>,
    #[serde(rename = "scans")]
    _scans: Option<Value>,
    flange_from_camera: Option<Value>,
    world_from_base: Option<Value>,
    base_from_camera: Option<Value>,
    preprocess: Option<RawPreprocess>,
    views: Vec<RawView>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPreprocess {
    min_depth: Option<Value>,
    max_depth: Option<Value>,
    max_depth_ratio: Option<f64>,
    depth_stride: Option<u32>,
    ray_plane_k: Option<usize>,
    voxel: Option<Value>,
    outliers: Option<RawOutliers>,
    normals_k: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutliers {
    #[serde(default = "default_k")]
    k: usize,
    #[serde(default = "default_std_ratio")]
    std_ratio: f64,
    #[serde(default = "default_true")]
    enabled: bool,
}

fn default_k() -> usize {
    20
}
fn default_std_ratio() -> f64 {
    2.0
}
fn default_true() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawView {
    name: Option<String>,
    cloud: Option<String>,
    depth: Option<String>,
    intrinsics: Option<String>,
    color: Option<String>,
    depth_scale: Option<f64>,
    world_from_camera: Option<Value>,
    base_from_flange: Option<Value>,
    // Hand-eye data (`cellscan handeye`) and the simulator's inline copy of `base_from_flange`: ignored.
    #[serde(rename = "camera_from_target")]
    _camera_from_target: Option<Value>,
    #[serde(rename = "base_from_flange_matrix")]
    _base_from_flange_matrix: Option<Value>,
}

struct Ctx<'a> {
    file: &'a Path,
    dir: PathBuf,
    unit: LengthUnit,
    /// The set's default intrinsics file for depth views.
    intrinsics: Option<&'a str>,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::Field {
            file: self.file.to_path_buf(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }

    fn length(&self, v: &Value, field: &str) -> Result<f64, Error> {
        let m = match v {
            Value::Number(n) => n.as_f64().map(|x| x * self.unit.metres()),
            Value::String(s) => Some(parse_length(s).map_err(|e| self.err(field, e.to_string()))?),
            _ => None,
        };
        match m {
            Some(x) if x.is_finite() && x >= 0.0 => Ok(x),
            _ => Err(self.err(
                field,
                format!(
                    "expected a length >= 0 (a number in {} or a string like \"2mm\"), found {v}",
                    self.unit.symbol()
                ),
            )),
        }
    }

    fn pose(&self, v: &Value, field: &str) -> Result<Iso3, Error> {
        let pose = match v {
            Value::String(rel) => cellscan_io::read_pose_file(&self.path(rel))
                .map_err(|e| self.err(field, e.to_string()))?,
            Value::Object(_) => {
                parse_pose(&v.to_string()).map_err(|e| self.err(field, e.to_string()))?
            }
            _ => return Err(self.err(field, "expected a pose object or the path of a pose file")),
        };
        Ok(pose.in_metres(self.unit))
    }
}

impl ViewSet {
    /// Reads a view-set file: TOML for `.toml`, JSON otherwise.
    ///
    /// # Errors
    /// [`Error::Read`], [`Error::Syntax`] (the parser's line and column), [`Error::Field`] (the field's
    /// path, e.g. `views[2].base_from_flange`, and what is wrong with it). View data files are read later,
    /// by [`ViewSet::load_view`]; their existence is checked here.
    pub fn load(file: &Path) -> Result<Self, Error> {
        let text = cellscan_io::read_text_file(file).map_err(|cause| Error::Read {
            file: file.to_path_buf(),
            cause,
        })?;
        let toml = file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        Self::parse(&text, toml, file)
    }

    /// Parses view-set text (`toml` or JSON); `file` names it in errors and anchors relative paths.
    ///
    /// # Errors
    /// As [`ViewSet::load`].
    pub fn parse(text: &str, toml: bool, file: &Path) -> Result<Self, Error> {
        let syntax = |message: String| Error::Syntax {
            file: file.to_path_buf(),
            message,
        };
        let raw: RawSet = if toml {
            toml::from_str(text).map_err(|e| syntax(e.to_string()))?
        } else {
            serde_json::from_str(text).map_err(|e| syntax(e.to_string()))?
        };
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut ctx = Ctx {
            file,
            dir,
            unit: LengthUnit::Metre,
            intrinsics: raw.intrinsics.as_deref(),
        };
        let unit = raw.unit.as_deref().ok_or_else(|| {
            ctx.err(
                "unit",
                "missing: declare the unit of the clouds and poses, e.g. \"mm\" or \"m\"",
            )
        })?;
        ctx.unit = unit
            .parse()
            .map_err(|e: cellscan_geom::ParseLengthError| ctx.err("unit", e.to_string()))?;
        let rig = rig(&ctx, &raw)?;
        let preprocess = preprocess(&ctx, raw.preprocess.as_ref())?;
        if raw.views.is_empty() {
            return Err(ctx.err("views", "no views"));
        }
        let views = raw
            .views
            .iter()
            .enumerate()
            .map(|(i, v)| view(&ctx, &rig, i, v))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, v) in views.iter().enumerate() {
            if views[..i].iter().any(|w| w.name == v.name) {
                return Err(ctx.err(
                    format!("views[{i}].name"),
                    format!("\"{}\" is used twice", v.name),
                ));
            }
        }
        Ok(ViewSet {
            file: Some(file.to_path_buf()),
            unit: ctx.unit,
            rig,
            views,
            preprocess,
        })
    }
}

/// Checks the optional `mount` against the hand-eye field the set gives.
fn check_mount(ctx: &Ctx, raw: &RawSet) -> Result<(), Error> {
    let Some(mount) = raw.mount.as_deref() else {
        return Ok(());
    };
    let (needs, has) = match mount {
        "eye_in_hand" => ("flange_from_camera", raw.flange_from_camera.is_some()),
        "eye_to_hand" => ("base_from_camera", raw.base_from_camera.is_some()),
        "world" => {
            return if raw.flange_from_camera.is_some() || raw.base_from_camera.is_some() {
                Err(ctx.err("mount", "\"world\" takes no hand-eye transform"))
            } else {
                Ok(())
            };
        }
        other => {
            return Err(ctx.err(
                "mount",
                format!("\"{other}\": expected \"eye_in_hand\", \"eye_to_hand\" or \"world\""),
            ));
        }
    };
    if has {
        Ok(())
    } else {
        Err(ctx.err(
            needs,
            format!("missing: mount \"{mount}\" needs the hand-eye transform `{needs}`"),
        ))
    }
}

fn rig(ctx: &Ctx, raw: &RawSet) -> Result<Rig, Error> {
    check_mount(ctx, raw)?;
    match (&raw.flange_from_camera, &raw.base_from_camera) {
        (Some(_), Some(_)) => Err(ctx.err(
            "base_from_camera",
            "give flange_from_camera (eye-in-hand) or base_from_camera (eye-to-hand), not both",
        )),
        (Some(fc), None) => Ok(Rig::EyeInHand {
            flange_from_camera: ctx.pose(fc, "flange_from_camera")?,
            world_from_base: match &raw.world_from_base {
                Some(v) => ctx.pose(v, "world_from_base")?,
                None => Iso3::identity(),
            },
        }),
        (None, Some(bc)) => {
            if raw.world_from_base.is_some() {
                return Err(ctx.err(
                    "world_from_base",
                    "not used with base_from_camera (the world is the flange frame)",
                ));
            }
            Ok(Rig::EyeToHand {
                base_from_camera: ctx.pose(bc, "base_from_camera")?,
            })
        }
        (None, None) => {
            if raw.world_from_base.is_some() {
                return Err(ctx.err("world_from_base", "needs flange_from_camera"));
            }
            Ok(Rig::World)
        }
    }
}

fn preprocess(ctx: &Ctx, raw: Option<&RawPreprocess>) -> Result<Preprocess, Error> {
    let mut p = Preprocess::default();
    let Some(raw) = raw else { return Ok(p) };
    if let Some(v) = &raw.min_depth {
        p.min_depth_m = ctx.length(v, "preprocess.min_depth")?;
    }
    if let Some(v) = &raw.max_depth {
        p.max_depth_m = ctx.length(v, "preprocess.max_depth")?;
    }
    if p.min_depth_m > p.max_depth_m {
        return Err(ctx.err("preprocess.min_depth", "is beyond max_depth"));
    }
    match raw.max_depth_ratio {
        Some(0.0) => p.max_depth_ratio = None,
        Some(r) if r.is_finite() && r >= 1.0 => p.max_depth_ratio = Some(r),
        Some(r) => {
            return Err(ctx.err(
                "preprocess.max_depth_ratio",
                format!("{r} is not 0 (off) or at least 1"),
            ));
        }
        None => {}
    }
    if let Some(s) = raw.depth_stride {
        if s == 0 {
            return Err(ctx.err("preprocess.depth_stride", "must be at least 1"));
        }
        p.depth_stride = s;
    }
    match raw.ray_plane_k {
        Some(0) => p.ray_plane_k = None,
        Some(k) if k >= 5 => p.ray_plane_k = Some(k),
        Some(k) => {
            return Err(ctx.err(
                "preprocess.ray_plane_k",
                format!("{k} is not 0 (off) or at least 5"),
            ));
        }
        None => {}
    }
    if let Some(v) = &raw.voxel {
        let voxel = ctx.length(v, "preprocess.voxel")?;
        if voxel <= 0.0 {
            return Err(ctx.err("preprocess.voxel", "must be positive"));
        }
        p.voxel_m = Some(voxel);
    }
    if let Some(o) = &raw.outliers {
        if o.k == 0 || !(o.std_ratio.is_finite() && o.std_ratio > 0.0) {
            return Err(ctx.err(
                "preprocess.outliers",
                "k must be >= 1 and std_ratio positive",
            ));
        }
        p.outliers = o.enabled.then_some((o.k, o.std_ratio));
    }
    if let Some(k) = raw.normals_k {
        if k < 3 {
            return Err(ctx.err("preprocess.normals_k", "must be at least 3"));
        }
        p.normals_k = k;
    }
    Ok(p)
}

fn view(ctx: &Ctx, rig: &Rig, i: usize, raw: &RawView) -> Result<ViewSpec, Error> {
    let field = |f: &str| format!("views[{i}].{f}");
    let existing = |rel: &str, f: &str| -> Result<PathBuf, Error> {
        let p = ctx.path(rel);
        if p.is_file() {
            Ok(p)
        } else {
            Err(ctx.err(field(f), format!("{} does not exist", p.display())))
        }
    };
    let source = match (&raw.cloud, &raw.depth) {
        // Both: the cloud is the view's points, the depth image its raw form (as the simulator writes).
        (Some(c), Some(_)) if raw.intrinsics.is_none() && raw.color.is_none() => {
            ViewSource::CloudFile {
                path: existing(c, "cloud")?,
                unit: ctx.unit,
            }
        }
        (Some(c), None) => {
            if raw.intrinsics.is_some() || raw.color.is_some() || raw.depth_scale.is_some() {
                return Err(ctx.err(
                    field("cloud"),
                    "intrinsics, color and depth_scale go with depth, not cloud",
                ));
            }
            ViewSource::CloudFile {
                path: existing(c, "cloud")?,
                unit: ctx.unit,
            }
        }
        (None, Some(d)) => {
            let intrinsics = raw
                .intrinsics
                .as_deref()
                .or(ctx.intrinsics)
                .ok_or_else(|| {
                    ctx.err(
                        field("intrinsics"),
                        "missing (needed with depth, per view or for the set)",
                    )
                })?;
            if let Some(s) = raw.depth_scale
                && !(s.is_finite() && s > 0.0)
            {
                return Err(ctx.err(
                    field("depth_scale"),
                    "must be positive (metres per depth unit)",
                ));
            }
            ViewSource::Depth {
                depth: existing(d, "depth")?,
                intrinsics: existing(intrinsics, "intrinsics")?,
                color: raw
                    .color
                    .as_deref()
                    .map(|c| existing(c, "color"))
                    .transpose()?,
                depth_scale: raw.depth_scale,
            }
        }
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                field("cloud"),
                "give cloud, or depth with its intrinsics and color, not both",
            ));
        }
        (None, None) => {
            return Err(ctx.err(
                field("cloud"),
                "missing: give cloud (a file) or depth (+ intrinsics)",
            ));
        }
    };
    let (world_from_camera, base_from_flange) = match (
        rig,
        &raw.world_from_camera,
        &raw.base_from_flange,
    ) {
        (Rig::World, Some(v), None) => (ctx.pose(v, &field("world_from_camera"))?, None),
        (Rig::World, _, Some(_)) => {
            return Err(ctx.err(
                field("base_from_flange"),
                "needs flange_from_camera (eye-in-hand) or base_from_camera (eye-to-hand) at the top level",
            ));
        }
        (Rig::World, None, None) => return Err(ctx.err(field("world_from_camera"), "missing")),
        (_, None, Some(v)) => {
            let base_from_flange = ctx.pose(v, &field("base_from_flange"))?;
            (
                rig.world_from_camera(&base_from_flange),
                Some(base_from_flange),
            )
        }
        (_, Some(_), _) => {
            return Err(ctx.err(
                field("world_from_camera"),
                "the set has a hand-eye transform: give base_from_flange",
            ));
        }
        (_, None, None) => return Err(ctx.err(field("base_from_flange"), "missing")),
    };
    Ok(ViewSpec {
        name: raw.name.clone().unwrap_or_else(|| format!("view{i}")),
        source,
        world_from_camera,
        base_from_flange,
    })
}
