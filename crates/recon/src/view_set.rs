//! A view set: the views of one reconstruction, where each one's data is, and its starting pose.
//!
//! The file format (JSON or TOML) is documented in the crate README and parsed by
//! [`ViewSet::load`]; a set can also be built in code, with clouds in memory ([`ViewSource::Cloud`]).

use crate::Error;
use cellscan_cloud::PointCloud;
use cellscan_geom::{Iso3, LengthUnit};
use cellscan_io::{DepthToCloudParams, ReadOptions};
use std::path::PathBuf;

/// How the starting poses were given: the frames the robot and the camera are in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rig {
    /// Each view gives `world_from_camera` directly.
    World,
    /// The camera on the flange: `world_from_camera = world_from_base · base_from_flange · flange_from_camera`.
    EyeInHand {
        /// The hand-eye transform.
        flange_from_camera: Iso3,
        /// Where the robot base is in the world (identity: the world is the base frame).
        world_from_base: Iso3,
    },
    /// The camera fixed, the part on the flange; the world is the flange (part) frame:
    /// `world_from_camera = (base_from_flange)⁻¹ · base_from_camera`.
    EyeToHand {
        /// The fixed camera in the robot base frame.
        base_from_camera: Iso3,
    },
}

impl Rig {
    /// The camera pose of a view from the robot's flange pose (`World` takes it as `world_from_camera`).
    pub fn world_from_camera(&self, base_from_flange: &Iso3) -> Iso3 {
        match self {
            Self::World => *base_from_flange,
            Self::EyeInHand {
                flange_from_camera,
                world_from_base,
            } => world_from_base * base_from_flange * flange_from_camera,
            Self::EyeToHand { base_from_camera } => base_from_flange.inverse() * base_from_camera,
        }
    }
}

/// Where a view's points come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ViewSource {
    /// A cloud already in memory, camera frame, metres.
    Cloud(PointCloud),
    /// A cloud file (PLY, PCD, XYZ, E57, ...), camera frame, in `unit`.
    CloudFile {
        /// The file.
        path: PathBuf,
        /// Its coordinates' unit.
        unit: LengthUnit,
    },
    /// A depth image with its intrinsics and an optional registered color image.
    Depth {
        /// The 16-bit depth image.
        depth: PathBuf,
        /// The camera JSON (RealSense, Open3D or plain).
        intrinsics: PathBuf,
        /// A color image of the same size.
        color: Option<PathBuf>,
        /// Metres per depth unit; `None`: the intrinsics file's `depth_scale`, else 0.001.
        depth_scale: Option<f64>,
    },
}

/// One view.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSpec {
    /// A name for reports (default `view<index>`).
    pub name: String,
    /// Its points.
    pub source: ViewSource,
    /// The starting pose, metres.
    pub world_from_camera: Iso3,
    /// The robot's flange pose it came from, when the rig gave one (metres).
    pub base_from_flange: Option<Iso3>,
}

/// Length limits and filters applied to every view, in its camera frame, before registration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preprocess {
    /// Points nearer to the camera than this are dropped, metres. Default 0.
    pub min_depth_m: f64,
    /// Points farther than this are dropped, metres. Default infinite.
    pub max_depth_m: f64,
    /// Points farther than this multiple (at least 1) of the view's median range, among the points
    /// within the absolute limits, are dropped too. Default `Some(3.0)`; `None`: no relative limit.
    /// A stereo camera's depth noise grows with the square of the range, so such a point carries
    /// at least 9 times the noise of the view's median point: it is the background (floor, walls),
    /// not the part the views look at. At full resolution the voxel grid keeps that background
    /// dense (a 3 mm voxel averages about 25 pixels of a D435i's 848x480 at 0.35 m, 1-2 at 1.5 m),
    /// and its noise then steered the pairs: 8 views of the door cell at 848x480 gave 0.24-1.10°
    /// worst relative rotation (seeds 11-14), 0.044-0.083° with this limit (priors at 1° / 5 mm).
    /// When something near fills more than half a view (a gripper at 0.1 m), the limit falls close
    /// behind it and may cut the part: turn it off or set `max_depth_m` instead.
    pub max_depth_ratio: Option<f64>,
    /// Use every `stride`-th pixel of depth images. Default 1.
    pub depth_stride: u32,
    /// The ray-plane filter before the voxel grid ([`cellscan_filter::ray_plane_filter`]): each
    /// point moved along its camera ray onto the plane of at most this many angular neighbours
    /// (49: 7 x 7 pixels of a depth image) within [`RAY_PLANE_RADIUS_VOXELS`] voxels, one plane per
    /// voxel-wide patch of directions. Default `Some(49)`; `None`: off.
    /// A depth camera's noise is along the ray and as large as the voxel (D435i at 0.52 m: 2.7 mm),
    /// so the voxel grid alone leaves the surface as thick as before, in layers, and the pairs
    /// follow that noise. 8 views of the door cell at 848x480 (`examples/pair_truth`, seeds 11-14,
    /// all 28 pairs registered from the truth): mean pair error 0.036-0.068° without it,
    /// 0.015-0.020° with it; worst 0.088-0.75° → 0.038-0.050°. 25 neighbours with a plane per point
    /// gave 0.018-0.020° but a worst relative pose over 0.3 mm on two seeds of four; 81 and 121
    /// neighbours did as well as 49, with more smoothing.
    pub ray_plane_k: Option<usize>,
    /// Voxel-average downsampling, metres. Default `None`: [`crate::ReconParams::voxel_m`].
    pub voxel_m: Option<f64>,
    /// Statistical outlier removal `(k, std_ratio)`. Default `Some((20, 2.0))`.
    pub outliers: Option<(usize, f64)>,
    /// Neighbours for the normals (oriented to the camera origin). Default 20.
    pub normals_k: usize,
}

impl Default for Preprocess {
    fn default() -> Self {
        Self {
            min_depth_m: 0.0,
            max_depth_m: f64::INFINITY,
            max_depth_ratio: Some(3.0),
            depth_stride: 1,
            ray_plane_k: Some(49),
            voxel_m: None,
            outliers: Some((20, 2.0)),
            normals_k: 20,
        }
    }
}

/// The ray-plane filter's support radius, in voxels of the view's grid: it smooths at the scale the
/// grid and the normals (20 neighbours, about 2.5 voxels) keep anyway, no coarser; a view sparser
/// than that is left as it is.
pub const RAY_PLANE_RADIUS_VOXELS: f64 = 2.0;

/// The views of one reconstruction.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSet {
    /// The file it was read from (`None` when built in code).
    pub file: Option<PathBuf>,
    /// The unit the file declared.
    pub unit: LengthUnit,
    /// How the starting poses were given.
    pub rig: Rig,
    /// The views, in order.
    pub views: Vec<ViewSpec>,
    /// Per-view preprocessing.
    pub preprocess: Preprocess,
}

impl ViewSet {
    /// A set of in-memory clouds (camera frame, metres) with their starting `world_from_camera`.
    pub fn from_clouds(views: Vec<(String, PointCloud, Iso3)>) -> Self {
        Self {
            file: None,
            unit: LengthUnit::Metre,
            rig: Rig::World,
            views: views
                .into_iter()
                .map(|(name, cloud, world_from_camera)| ViewSpec {
                    name,
                    source: ViewSource::Cloud(cloud),
                    world_from_camera,
                    base_from_flange: None,
                })
                .collect(),
            preprocess: Preprocess::default(),
        }
    }

    /// Loads view `index`'s points in its camera frame, metres (no preprocessing).
    ///
    /// # Errors
    /// [`Error::ViewFile`] or [`Error::Depth`], naming the view and its file.
    pub fn load_view(&self, index: usize) -> Result<PointCloud, Error> {
        let view = &self.views[index];
        let file_err = |source| Error::ViewFile {
            view: index,
            name: view.name.clone(),
            source,
        };
        match &view.source {
            ViewSource::Cloud(c) => Ok(c.clone()),
            ViewSource::CloudFile { path, unit } => {
                let opts = ReadOptions {
                    unit: Some(*unit),
                    ..ReadOptions::default()
                };
                cellscan_io::read_cloud(path, &opts).map_err(file_err)
            }
            ViewSource::Depth {
                depth,
                intrinsics,
                color,
                depth_scale,
            } => {
                let camera = cellscan_io::read_camera(intrinsics).map_err(file_err)?;
                let image = cellscan_io::read_depth_image(depth).map_err(file_err)?;
                let color = match color {
                    Some(c) => Some(cellscan_io::read_color_image(c).map_err(file_err)?),
                    None => None,
                };
                let params = DepthToCloudParams {
                    depth_scale: depth_scale.or(camera.depth_scale).unwrap_or(0.001),
                    min_depth_m: self.preprocess.min_depth_m,
                    max_depth_m: self.preprocess.max_depth_m,
                    stride: self.preprocess.depth_stride,
                };
                cellscan_io::depth_to_cloud(&image, &camera.intrinsics, color.as_ref(), &params)
                    .map_err(|source| Error::Depth {
                        view: index,
                        name: view.name.clone(),
                        source,
                    })
            }
        }
    }
}
