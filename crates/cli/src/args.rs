//! The command line as parsed by clap, before validation (ripgrep's lowargs/hiargs split).

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// cellscan: robot cells from 3D scans (reconstruction, hand-eye and CAD calibration, paint paths).
#[derive(Debug, Parser)]
#[command(name = "cellscan", version, about, long_about = None)]
pub struct Cli {
    /// The verb to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The verbs.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print what a cloud or mesh file holds: format, points, attributes, bounding box.
    #[command(
        after_help = "Examples:\n  cellscan info scan.ply\n  cellscan info part.stl --unit mm --json"
    )]
    Info(InfoArgs),
    /// Convert between cloud and mesh formats, chosen by extension.
    #[command(
        after_help = "Examples:\n  cellscan convert scan.pcd scan.ply\n  cellscan convert part.stl part.obj --unit-in mm --unit-out m\n  cellscan convert cloud.ply cloud.xyz --ascii"
    )]
    Convert(ConvertArgs),
    /// Back-project a depth image (16-bit PNG or TIFF) into a point cloud in the camera frame.
    #[command(
        name = "depth2cloud",
        after_help = "Examples:\n  cellscan depth2cloud --depth d.png --intrinsics cam.json -o view.ply\n  cellscan depth2cloud --depth d.png --fx 525 --fy 525 --cx 319.5 --cy 239.5 --depth-scale 0.001 --color c.jpg --max-depth 3m -o view.ply"
    )]
    Depth2Cloud(Depth2CloudArgs),
    /// Clean a cloud: crop, remove the table plane, keep the part, downsample, smooth, normals.
    #[command(
        after_help = concat!(
            "Examples:\n  cellscan filter view.ply --crop-box -0.3,-0.3,0.2,0.3,0.3,0.9 --remove-plane 3mm --largest-cluster 5mm --voxel 2mm --mean 10 --sor 20,2.0 --normals 20 -o clean.ply\n  cellscan filter scan.pcd --voxel 5mm --normals r1cm,30 -o down.ply --json\n\n",
            "Steps run in the order they are given; each prints points in, points out and its time."
        )
    )]
    Filter(Box<FilterArgs>),
    /// Align SOURCE to TARGET (ICP family, cellscan ICP by default; global registration with --global).
    #[command(
        after_help = "Examples:\n  cellscan register view1.ply view0.ply --init guess.json --output-transform t.json\n  cellscan register scan.pcd cad.ply --global --voxel 5mm --method gicp --estimate-normals -o aligned.ply --json\n\nThe transform written is target_from_source (maps source points into the target frame), row-major, in the clouds' unit."
    )]
    Register(Box<RegisterArgs>),
    /// Hand-eye calibration (AX = XB) from robot poses and target poses.
    #[command(
        after_help = "Examples:\n  cellscan handeye pairs.json -o handeye.json\n  cellscan handeye TransformPairsInput.yml --eye-to-hand --method all --json\n  cellscan handeye --scans viewset.json -o handeye.json\n\nPAIRS.json: {\"unit\": \"mm\", \"stations\": [{\"base_from_flange\": {...}, \"camera_from_target\": {...}}, ...]} with poses in any cellscan pose form (TOML too); an OpenCV FileStorage .yml/.yaml of T1_i (base_from_flange) / T2_i (camera_from_target) pairs is read as well.\n--scans VIEWS.json: scans of a fixed object from several robot poses (no target): pairwise ICP, AX = XB, then X refined jointly with the multi-view registration."
    )]
    Handeye(HandeyeArgs),
    /// Calibrate the cell against its CAD (three-plane corners) and move off-line programs into the real frame.
    #[command(
        after_help = "Examples:\n  cellscan calibrate --cad cell.stl --cad-unit mm --scan scan.ply -o calib.json --report calib.md\n  cellscan calibrate --cad cell.stl --cad-unit mm --scan scan.ply --init nominal.json --program path.json --program-out path_real.json\n  cellscan calibrate --cad cell.stl --cad-unit mm --scan scan.ply --global --program path.csv --program-out path.src --robot kuka\n\ncalib.json holds scan_from_cad as {\"matrix\": ..., \"unit\": ...} in the scan's unit, every corner with its residuals before and after, and the summary."
    )]
    Calibrate(Box<crate::commands::calibrate::CalibrateArgs>),
    /// Make synthetic scenes with known ground truth (views, robot poses, hand-eye pairs, CAD, laser scans).
    #[command(
        after_help = "Examples:\n  cellscan simulate --list\n  cellscan simulate door_cell -o sim/ --seed 1\n  cellscan simulate my_cell.toml -o sim/\n  cellscan simulate panel --points 1000000 --noise 0.5mm -o panel.ply\n\nA scene writes a folder: viewset.json (for reconstruct; viewset_depth.json with the depth PNGs), handeye.json (for handeye, with a target), views/*.ply, depth/*.png + intrinsics.json, poses/*.json, cad/ and scans/ (for calibrate), truth.json (every true frame, the arm's joint angles per view, the views out of reach).\n`panel` writes one cloud: the peer benchmark's car-door test panel."
    )]
    Simulate(SimulateArgs),
    /// Plan a raster spray path on a model, simulate the film it lays, write the path (and a robot program).
    #[command(
        after_help = "Examples:\n  cellscan paint model.ply --spray-width 100mm --standoff 150mm --speed 200mm/s -o path.json\n  cellscan paint door.stl --unit mm --overlap auto --target-thickness 40 --thickness film.ply -o path.json --json\n  cellscan paint model.ply --robot dobot --program paint.lua --base-from-model base_from_model.json -o path.json\n\nPATH.json: {\"passes\": [[{\"position\": [x,y,z], \"tool_z\": [x,y,z], \"spray\": true, \"speed\": v}, ...], ...], \"thickness\": {\"mean\", \"std\", \"min\", \"max\", \"within_tolerance\", \"unpainted_area\"}} in metres and m/s (film in µm), in the model frame or the robot base frame with --base-from-model."
    )]
    Paint(Box<crate::commands::paint::PaintArgs>),
    /// Fuse the views of a view set into one model (pairwise ICP, pose graph with robot priors, fusion).
    #[command(
        after_help = "Examples:\n  cellscan reconstruct views.json -o model.ply --poses poses.json --report report.json\n  cellscan reconstruct sim/viewset.json -o model.ply --anchor view0 --require-connected --json\n\nVIEWS.json: {\"unit\": \"mm\", \"flange_from_camera\": {...}, \"views\": [{\"cloud\": \"v0.ply\", \"base_from_flange\": {...}}, ...]} (or base_from_camera for eye-to-hand, or world_from_camera per view); the format is in the README. The model and poses are written in metres."
    )]
    Reconstruct(crate::commands::reconstruct::ReconstructArgs),
    /// Rebuild a job's self-contained HTML report (3D view, stage tables, renders) from its output folder.
    #[command(
        after_help = "Examples:\n  cellscan report job_out/\n  cellscan report job_out/ -o /tmp/report.html --max-points 50000 --json\n\nDIR/report.json names the stages and the layer files: {\"title\": ..., \"stages\": [{\"name\", \"status\": \"ok|warn|failed|skipped\", \"rows\": [[k, v], ...], \"table\": {\"header\": [...], \"rows\": [[...]]}, \"summary\": {...}}], \"layers\": [{\"name\", \"kind\": \"cloud|path\", \"file\", \"color\": \"normal|rgb|thickness|intensity|height|uniform\"}], \"images\": [{\"name\", \"file\"}], \"renders\": [{\"name\", \"view\": [x,y,z], \"layers\": [...]}]}. The page needs no network."
    )]
    Report(crate::commands::report::ReportArgs),
    /// RealSense recordings (.bag): list the streams, extract depth, color, intrinsics and a view set.
    #[command(
        after_help = "Examples:\n  cellscan bag info scan.bag\n  cellscan bag extract scan.bag -o views/ --every 10 --align depth\n  cellscan bag extract scan.bag -o views/ --robot-poses robot.csv --pose-unit mm --hand-eye flange_from_camera.json --pose-tolerance 20ms\n  cellscan reconstruct views/viewset.json -o part.ply\n\nPOSES.csv: time,x,y,z,qx,qy,qz,qw (or time,x,y,z,rx,ry,rz with --pose-convention dobot|kuka|abb|ur), time in seconds on the clock chosen by --time; a frame with no pose within --pose-tolerance is skipped and named."
    )]
    Bag(crate::commands::bag::BagArgs),
    /// Record a RealSense camera to a .bag (needs the `realsense` build feature and librealsense2).
    #[command(
        after_help = "Examples:\n  cellscan capture -o scan.bag --frames 90\n  cellscan capture -o scan.bag --width 1280 --height 720 --color-width 0\n\nBuilt without the `realsense` feature (the default), the verb says so and exits with code 2."
    )]
    Capture(crate::commands::capture::CaptureArgs),
    /// Run a whole job from one TOML file: hand-eye, filter, reconstruct, calibrate, paint, report.
    #[command(
        after_help = "Examples:\n  cellscan run job.toml\n  cellscan run job.toml --force --verbose\n\nStages run in order; a stage whose inputs and settings have not changed is skipped, an interrupted run resumes, a failing stage names itself and keeps the earlier outputs. The job file format (every key) is in crates/cli/src/job/file.rs and the README; `cellscan demo` writes a complete one."
    )]
    Run(crate::commands::run::RunArgs),
    /// The whole mission on a simulated cell, checked against its ground truth (no hardware, no data).
    #[command(
        after_help = "Examples:\n  cellscan demo\n  cellscan demo --out /tmp/demo --seed 7\n\nSimulates the built-in door cell (a D435i-like camera on a NOVA5-like arm around a car-door panel, a laser-scanned cell with its CAD), writes OUT/job.toml and runs it like `cellscan run`, then prints each stage's error against the truth. Exit code 1 when a stage misses its goal."
    )]
    Demo(crate::commands::demo::DemoArgs),
}

/// How coordinates of an input file are read.
#[derive(Debug, Args)]
pub struct InputArgs {
    /// Unit of the input coordinates (m, cm, mm, um, in, ft); default metres.
    #[arg(long = "unit", value_name = "UNIT")]
    pub unit: Option<String>,
    /// Keep points with NaN/infinite coordinates (organized clouds keep their grid).
    #[arg(long)]
    pub keep_invalid: bool,
    /// Fail when a point has NaN/infinite coordinates instead of dropping it.
    #[arg(long, conflicts_with = "keep_invalid")]
    pub strict: bool,
}

/// `cellscan info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The file (.ply, .pcd, .xyz/.csv/.txt/.pts, .stl, .obj, .e57).
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Text or binary output.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum EncodingArg {
    /// The format's binary form.
    Binary,
    /// The format's text form.
    Ascii,
    /// PCD binary_compressed (LZF).
    Compressed,
}

/// `cellscan convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input file.
    pub input: PathBuf,
    /// Output file (its extension picks the format).
    pub output: PathBuf,
    /// Write the format's text form.
    #[arg(long, conflicts_with_all = ["binary", "compressed"])]
    pub ascii: bool,
    /// Write the format's binary form (the default).
    #[arg(long, conflicts_with = "compressed")]
    pub binary: bool,
    /// Write PCD binary_compressed.
    #[arg(long)]
    pub compressed: bool,
    /// Unit of the input coordinates; default metres.
    #[arg(long, value_name = "UNIT")]
    pub unit_in: Option<String>,
    /// Unit to write the output coordinates in; default metres.
    #[arg(long, value_name = "UNIT")]
    pub unit_out: Option<String>,
    /// Keep points with NaN/infinite coordinates.
    #[arg(long)]
    pub keep_invalid: bool,
    /// Fail on NaN/infinite coordinates instead of dropping them.
    #[arg(long, conflicts_with = "keep_invalid")]
    pub strict: bool,
    /// Print what was done as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `cellscan depth2cloud`.
#[derive(Debug, Args)]
pub struct Depth2CloudArgs {
    /// 16-bit depth image (PNG or TIFF).
    #[arg(long)]
    pub depth: PathBuf,
    /// Intrinsics JSON (RealSense-style fx/fy/ppx/ppy/width/height[/depth_scale], or Open3D PinholeCameraIntrinsic).
    #[arg(long, required_unless_present_all = ["fx", "fy", "cx", "cy"])]
    pub intrinsics: Option<PathBuf>,
    /// Focal length in x, pixels (instead of --intrinsics).
    #[arg(long, conflicts_with = "intrinsics")]
    pub fx: Option<f64>,
    /// Focal length in y, pixels.
    #[arg(long, conflicts_with = "intrinsics")]
    pub fy: Option<f64>,
    /// Principal point x, pixels.
    #[arg(long, conflicts_with = "intrinsics")]
    pub cx: Option<f64>,
    /// Principal point y, pixels.
    #[arg(long, conflicts_with = "intrinsics")]
    pub cy: Option<f64>,
    /// Color image registered to the depth (same size; PNG or JPEG).
    #[arg(long)]
    pub color: Option<PathBuf>,
    /// Metres per depth unit (default: the intrinsics file's, else 0.001).
    #[arg(long)]
    pub depth_scale: Option<f64>,
    /// Drop points nearer than this (e.g. 0.1m, 100mm).
    #[arg(long)]
    pub min_depth: Option<String>,
    /// Drop points farther than this (e.g. 3m).
    #[arg(long)]
    pub max_depth: Option<String>,
    /// Output cloud file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print what was done as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `cellscan filter`.
#[derive(Debug, Args)]
pub struct FilterArgs {
    /// Input cloud file.
    pub input: PathBuf,
    /// Output cloud file.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub input_opts: InputArgs,
    /// Print the steps as JSON.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Read the whole file before the first step (by default a first voxel step streams the file).
    #[arg(long)]
    pub in_memory: bool,
    /// Keep the points inside an axis-aligned box (lengths).
    #[arg(long = "crop-box", id = "crop-box", value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub crop_box: Vec<String>,
    /// Keep points whose distance from the sensor (the frame origin) is within [MIN, MAX].
    #[arg(long = "crop-range", id = "crop-range", value_name = "MIN,MAX", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub crop_range: Vec<String>,
    /// Remove the largest plane (seeded RANSAC, inlier distance DIST).
    #[arg(long = "remove-plane", id = "remove-plane", value_name = "DIST", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub remove_plane: Vec<String>,
    /// Keep the largest Euclidean cluster (neighbour distance TOL).
    #[arg(long = "largest-cluster", id = "largest-cluster", value_name = "TOL", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub largest_cluster: Vec<String>,
    /// Voxel-average downsampling, grid anchored at the frame origin.
    #[arg(long = "voxel", id = "voxel", value_name = "SIZE", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub voxel: Vec<String>,
    /// Voxel-average downsampling, grid anchored at the minimum bound (as Open3D).
    #[arg(long = "voxel-o3d", id = "voxel-o3d", value_name = "SIZE", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub voxel_o3d: Vec<String>,
    /// Keep every K-th point.
    #[arg(long = "uniform", id = "uniform", value_name = "K", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub uniform: Vec<String>,
    /// Keep a seeded random fraction of the points.
    #[arg(long = "random", id = "random", value_name = "FRACTION[,SEED]", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub random: Vec<String>,
    /// Mean filter over the K nearest points or a radius (r5mm).
    #[arg(long = "mean", id = "mean", value_name = "K|rLEN", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub mean: Vec<String>,
    /// Mean filter along the normal only (keeps edges sharp; needs normals).
    #[arg(long = "mean-normal", id = "mean-normal", value_name = "K|rLEN", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub mean_normal: Vec<String>,
    /// Depth-camera noise removed along the rays from the sensor (the frame origin): each point
    /// moved onto the plane of its K nearest directions (at least 5); with rLEN only those within
    /// LEN, one plane per patch of directions LEN/2 wide, and a cloud mostly sparser than that is
    /// left alone.
    #[arg(long = "ray-plane", id = "ray-plane", value_name = "K[,rLEN]", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub ray_plane: Vec<String>,
    /// Statistical outlier removal: K neighbours, standard-deviation ratio.
    #[arg(long = "sor", id = "sor", value_name = "K,STD", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub sor: Vec<String>,
    /// Radius outlier removal: at least MIN neighbours within RADIUS.
    #[arg(long = "ror", id = "ror", value_name = "RADIUS,MIN", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub ror: Vec<String>,
    /// PCA normals (k nearest, radius or hybrid), oriented towards the sensor.
    #[arg(long = "normals", id = "normals", value_name = "K|rLEN|rLEN,MAX", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub normals: Vec<String>,
    /// Per-point covariances for GICP over the K nearest points.
    #[arg(long = "covariances", id = "covariances", value_name = "K", action = clap::ArgAction::Append, help_heading = "Steps (applied in the order given)")]
    pub covariances: Vec<String>,
    /// The steps in command-line order, filled from the argument matches (clap derive loses the order).
    #[arg(skip)]
    pub steps: Vec<(String, String)>,
}

/// Registration methods on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// cellscan ICP: multi-scale, annealed robust kernel, symmetric residuals (the default).
    Cellscan,
    /// Point-to-point.
    PointToPoint,
    /// Point-to-plane (needs target normals).
    PointToPlane,
    /// Symmetric point-to-plane (normals on both).
    Symmetric,
    /// Generalized ICP (covariances on both).
    Gicp,
    /// Colored ICP (colors on both, target normals).
    Colored,
}

/// `cellscan register`.
#[derive(Debug, Args)]
pub struct RegisterArgs {
    /// The cloud to move.
    pub source: PathBuf,
    /// The cloud to align it to.
    pub target: PathBuf,
    /// Method.
    #[arg(long, value_enum, default_value = "cellscan")]
    pub method: MethodArg,
    /// Robust kernel NAME:SCALE (l2, huber, cauchy, geman-mcclure, tukey), e.g. huber:1cm. Not for cellscan.
    #[arg(long)]
    pub kernel: Option<String>,
    /// Initial target_from_source pose file (any cellscan pose form), in the clouds' unit.
    #[arg(long, conflicts_with = "global")]
    pub init: Option<PathBuf>,
    /// Find the initial pose by global registration (FPFH + RANSAC), then refine.
    #[arg(long)]
    pub global: bool,
    /// Use FGR instead of RANSAC for --global.
    #[arg(long, requires = "global")]
    pub fgr: bool,
    /// Voxel size: downsampling before ICP (cellscan ICP: its finest level) and the --global feature scale.
    #[arg(long)]
    pub voxel: Option<String>,
    /// Largest correspondence distance (single-stage methods; cellscan: its coarsest stage).
    #[arg(long)]
    pub max_distance: Option<String>,
    /// Iteration cap (per stage for cellscan ICP).
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// Estimate the normals/covariances a method needs when a cloud lacks them.
    #[arg(long)]
    pub estimate_normals: bool,
    /// Unit of both clouds' coordinates (and of --init and the written transform); default metres.
    #[arg(long)]
    pub unit: Option<String>,
    /// Write the result as a pose file with fitness, inlier_rmse, iterations and stop.
    #[arg(long)]
    pub output_transform: Option<PathBuf>,
    /// Write the moved source cloud.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `cellscan handeye`.
#[derive(Debug, Args)]
pub struct HandeyeArgs {
    /// The stations: JSON or TOML station file, or OpenCV FileStorage YAML pairs.
    #[arg(required_unless_present = "scans")]
    pub pairs: Option<PathBuf>,
    /// Target-free: a view set (the `cellscan reconstruct` format, rig eye_in_hand or eye_to_hand with a
    /// starting guess of X and a base_from_flange per view) of scans of any fixed object.
    #[arg(long, conflicts_with = "pairs")]
    pub scans: Option<PathBuf>,
    /// With --scans: voxel size of the per-view downsampling when the view set gives none (default 3mm).
    #[arg(long)]
    pub voxel: Option<String>,
    /// The camera is on the flange: solve flange_from_camera (the default, unless the file says otherwise).
    #[arg(long, conflicts_with = "eye_to_hand")]
    pub eye_in_hand: bool,
    /// The camera is fixed in the cell and the target on the flange: solve base_from_camera.
    #[arg(long)]
    pub eye_to_hand: bool,
    /// Solver: all (every solver, the best seeds the refinement), tsai, park, horaud, andreff, daniilidis, shah.
    #[arg(long, default_value = "all")]
    pub method: String,
    /// Unit of the poses when the file does not declare one; default metres.
    #[arg(long)]
    pub unit: Option<String>,
    /// The refinement's noise model: auto (chosen by BIC), isotropic, per-axis, full, or with-robot (the
    /// target poses' noise plus an orientation error of the robot's flange).
    #[arg(long, default_value = "auto")]
    pub noise: String,
    /// Write the result (transforms as {"matrix": ...} in metres, residuals, warnings).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `cellscan simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// A built-in scene name (see --list), a TOML scene file, or `panel` for one sampled cloud.
    #[arg(required_unless_present = "list")]
    pub scene: Option<String>,
    /// Output folder (a scene) or cloud file (`panel`).
    #[arg(short, long, required_unless_present = "list")]
    pub output: Option<PathBuf>,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Name the built-in scenes.
    #[arg(long)]
    pub list: bool,
    /// `panel`: number of points.
    #[arg(long, default_value_t = 100_000)]
    pub points: usize,
    /// `panel`: Gaussian noise per axis (e.g. 0.5mm).
    #[arg(long, default_value = "0.5mm")]
    pub noise: String,
}
