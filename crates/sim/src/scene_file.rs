//! Scene files (TOML): the objects of a cell and, optionally, the arm, views, camera and scanner.
//!
//! ```toml
//! name = "my_cell"
//! [[objects]]
//! name = "door"
//! role = "part"                                   # "part" or "fixture" (the default)
//! shape = { kind = "panel", cell_m = 0.002 }      # panel | box | l_bracket | prism | mesh
//! position_m = [0.4, 0.0, 0.9]                    # world_from_object translation
//! rpy_deg = [0.0, 0.0, 90.0]                      # rotation Rz(yaw) Ry(pitch) Rx(roll)
//! [[objects]]
//! name = "table"
//! shape = { kind = "box", size_m = [1.0, 0.8, 0.04] }
//! [[objects]]
//! name = "bracket"
//! shape = { kind = "mesh", file = "bracket.stl", unit = "mm" }   # relative to this file
//! [arm]                                           # optional, as [`ArmSpec`]
//! mount = "eye_in_hand"
//! base = { position_m = [0.0, -0.2, 0.0] }        # world_from_base
//! camera = { position_m = [0.0, -0.06, 0.05], rpy_deg = [0.0, 0.0, 90.0] }
//! unreachable = "report"                          # views out of reach: report | skip | error
//! [arm.kinematics]                                # optional: a UR-type arm, a NOVA5 by default
//! d1_m = 0.240
//! [views]                                         # optional, a `ViewPlan`
//! kind = "hemisphere"
//! count = 8
//! radius_m = 0.35
//! min_elevation_deg = 40.0
//! max_elevation_deg = 80.0
//! [scanner]                                       # optional, a `LaserScanner`
//! azimuth_step_deg = 0.2
//! [[stations]]                                    # laser scanner stations
//! position_m = [2.0, 1.5, 1.4]
//! [target]                                        # optional calibration target (pose only)
//! position_m = [0.4, 0.2, 0.0]
//! error = { rotation_deg = 0.1, translation_mm = 0.5 }
//! ```

use crate::{
    Arm, DepthCamera, DepthNoise, Error, Intrinsics, Kinematics, LaserScanner, Mount, PoseNoise,
    Role, Scene, SceneObject, Shape, Simulation, Target, UnreachablePolicy, ViewPlan,
};
use cellscan_geom::{Iso3, LengthUnit, Rot3, Vec3};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A pose in a scene file: a translation in metres and roll-pitch-yaw in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation, metres.
    pub position_m: [f64; 3],
    /// Rotation `Rz(yaw) · Ry(pitch) · Rx(roll)`, `[roll, pitch, yaw]` in degrees.
    pub rpy_deg: [f64; 3],
}

impl PoseSpec {
    /// The transform.
    pub fn to_iso(&self) -> Iso3 {
        let [r, p, y] = self.rpy_deg.map(f64::to_radians);
        Iso3::from_parts(
            Vec3::from(self.position_m).into(),
            Rot3::from_euler_angles(r, p, y).into(),
        )
    }
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum ShapeSpec {
    Panel {
        #[serde(default = "default_cell")]
        cell_m: f64,
    },
    Box {
        size_m: [f64; 3],
    },
    LBracket {
        length_m: f64,
        height_m: f64,
        thickness_m: f64,
        width_m: f64,
    },
    Prism {
        profile_m: Vec<[f64; 2]>,
        depth_m: f64,
    },
    Mesh {
        file: PathBuf,
        unit: String,
    },
}

fn default_cell() -> f64 {
    0.002
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    name: String,
    #[serde(default)]
    role: Role,
    shape: ShapeSpec,
    #[serde(default)]
    position_m: [f64; 3],
    #[serde(default)]
    rpy_deg: [f64; 3],
}

/// How the camera is mounted, in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MountKind {
    /// Camera on the flange.
    #[default]
    EyeInHand,
    /// Camera fixed in the cell, part on the flange.
    EyeToHand,
}

/// The `[arm]` table.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmSpec {
    /// `world_from_base`.
    pub base: PoseSpec,
    /// The arm's geometry and joint limits (`[arm.kinematics]`, a NOVA5 by default).
    pub kinematics: Kinematics,
    /// Eye-in-hand or eye-to-hand.
    pub mount: MountKind,
    /// `flange_from_camera` (eye-in-hand) or `world_from_camera` (eye-to-hand).
    pub camera: PoseSpec,
    /// `flange_from_part` (eye-to-hand only).
    pub part: PoseSpec,
    /// Error of the reported flange poses.
    pub error: PoseNoise,
    /// Views out of reach: `"report"` (the default), `"skip"` or `"error"`.
    pub unreachable: UnreachablePolicy,
}

impl Default for ArmSpec {
    fn default() -> Self {
        Self {
            base: PoseSpec::default(),
            kinematics: Kinematics::nova5(),
            mount: MountKind::EyeInHand,
            camera: PoseSpec {
                position_m: [0.0, -0.06, 0.05],
                rpy_deg: [0.0, 0.0, 90.0],
            },
            part: PoseSpec {
                position_m: [0.0, 0.0, 0.08],
                rpy_deg: [0.0, 0.0, 0.0],
            },
            error: PoseNoise::default(),
            unreachable: UnreachablePolicy::Report,
        }
    }
}

/// The `[camera]` table: the D435i unless overridden.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct CameraSpec {
    width: u32,
    height: u32,
    hfov_deg: f64,
    vfov_deg: f64,
    min_depth_m: f64,
    max_depth_m: f64,
    noise: DepthNoise,
}

impl Default for CameraSpec {
    fn default() -> Self {
        let c = DepthCamera::default();
        Self {
            width: 848,
            height: 480,
            hfov_deg: 87.0,
            vfov_deg: 58.0,
            min_depth_m: c.min_depth_m,
            max_depth_m: c.max_depth_m,
            noise: c.noise,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    name: Option<String>,
    objects: Vec<Spanned<ObjectSpec>>,
    #[serde(default)]
    arm: ArmSpec,
    #[serde(default)]
    views: ViewPlan,
    #[serde(default)]
    camera: CameraSpec,
    #[serde(default)]
    scanner: LaserScanner,
    #[serde(default)]
    stations: Vec<PoseSpec>,
    #[serde(default)]
    target: Option<TargetSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetSpec {
    #[serde(default)]
    position_m: [f64; 3],
    #[serde(default)]
    rpy_deg: [f64; 3],
    #[serde(default = "target_error")]
    error: PoseNoise,
}

/// A detector's error on a target's pose: 0.1° and 0.5 mm.
fn target_error() -> PoseNoise {
    PoseNoise {
        rotation_deg: 0.1,
        translation_mm: 0.5,
    }
}

/// 1-based line and column of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Reads a scene file. Mesh files are found relative to the scene file's folder.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::SceneFile`] with the line, column and
/// field for bad TOML or a bad value.
pub fn read_scene_file(path: &Path) -> Result<Simulation, Error> {
    let text = cellscan_io::read_text_file(path)?;
    parse_scene(&text, path)
}

/// Parses scene-file text; `path` names the file in errors and is where mesh files are looked up from.
///
/// # Errors
/// As [`read_scene_file`].
pub fn parse_scene(text: &str, path: &Path) -> Result<Simulation, Error> {
    let at = |offset: usize, message: String| {
        let (line, column) = line_column(text, offset);
        Error::SceneFile {
            path: path.to_path_buf(),
            line,
            column,
            message,
        }
    };
    let file: SceneFile = toml::from_str(text)
        .map_err(|e| at(e.span().map_or(0, |s| s.start), e.message().to_string()))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut objects = Vec::with_capacity(file.objects.len());
    for spanned in &file.objects {
        let spec = spanned.get_ref();
        let shape = match &spec.shape {
            ShapeSpec::Panel { cell_m } => Shape::Panel { cell_m: *cell_m },
            ShapeSpec::Box { size_m } => Shape::Box { size: *size_m },
            ShapeSpec::LBracket {
                length_m,
                height_m,
                thickness_m,
                width_m,
            } => Shape::LBracket {
                length: *length_m,
                height: *height_m,
                thickness: *thickness_m,
                width: *width_m,
            },
            ShapeSpec::Prism { profile_m, depth_m } => Shape::Prism {
                profile: profile_m.clone(),
                depth: *depth_m,
            },
            ShapeSpec::Mesh { file, unit } => {
                let unit: LengthUnit = unit.parse().map_err(|e| {
                    at(
                        spanned.span().start,
                        format!("objects `{}`: shape.unit: {e}", spec.name),
                    )
                })?;
                Shape::MeshFile {
                    path: dir.join(file),
                    unit,
                }
            }
        };
        let pose = PoseSpec {
            position_m: spec.position_m,
            rpy_deg: spec.rpy_deg,
        };
        let object = SceneObject::new(&spec.name, spec.role, &shape, pose.to_iso()).map_err(
            |e| match e {
                Error::InvalidParameter { what, message } => {
                    at(spanned.span().start, format!("{what}: {message}"))
                }
                other => other,
            },
        )?;
        objects.push(object);
    }
    let arm = &file.arm;
    let mount = match arm.mount {
        MountKind::EyeInHand => Mount::EyeInHand {
            flange_from_camera: arm.camera.to_iso(),
        },
        MountKind::EyeToHand => Mount::EyeToHand {
            world_from_camera: arm.camera.to_iso(),
            flange_from_part: arm.part.to_iso(),
        },
    };
    let c = &file.camera;
    let intrinsics = Intrinsics::from_fov(c.width, c.height, c.hfov_deg, c.vfov_deg)
        .map_err(|e| at(0, format!("[camera] {e}")))?;
    let sim = Simulation {
        scene: Scene {
            name: file.name.unwrap_or_else(|| stem(path)),
            objects,
        },
        arm: Arm {
            world_from_base: arm.base.to_iso(),
            kinematics: arm.kinematics,
            unreachable: arm.unreachable,
            mount,
            error: arm.error,
        },
        plan: file.views,
        camera: DepthCamera {
            intrinsics,
            min_depth_m: c.min_depth_m,
            max_depth_m: c.max_depth_m,
            noise: c.noise,
        },
        scanner: file.scanner,
        stations: file.stations.iter().map(PoseSpec::to_iso).collect(),
        target: file.target.map(|t| Target {
            world_from_target: PoseSpec {
                position_m: t.position_m,
                rpy_deg: t.rpy_deg,
            }
            .to_iso(),
            error: t.error,
        }),
    };
    sim.validate().map_err(|e| match e {
        Error::InvalidParameter { what, message } => at(0, format!("{what}: {message}")),
        other => other,
    })?;
    Ok(sim)
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned())
}
