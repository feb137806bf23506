//! Writes small seed files for every fuzz target: `cargo run --example make_seeds -- CORPUS_DIR` fills
//! `CORPUS_DIR/<target>/` with clouds and meshes in every encoding cellscan writes, and with
//! hand-written pose, view-set, station, OpenCV YAML, robot pose log and job files, and small
//! RealSense bags (uncompressed, lz4, bz2). `scripts/fuzz.sh` runs it and
//! adds the small files of `../shared/data`.

use cellscan_bag::{CameraModel, Compression, FrameSpec, RecordingWriter, StreamId, StreamSpec};
use cellscan_cloud::{PointCloud, TriMesh};
use cellscan_geom::{Iso3, Point3f, Vec3f};
use cellscan_io::{ColorImage, DepthImage, Encoding, WriteOptions};
use std::path::{Path, PathBuf};

fn cloud(n: usize) -> PointCloud {
    let positions: Vec<Point3f> = (0..n)
        .map(|i| {
            let t = i as f32 * 0.37;
            Point3f::new(t.sin(), t.cos(), 0.1 * t)
        })
        .collect();
    let mut c = PointCloud::from_positions(positions);
    c.normals = Some(vec![Vec3f::new(0.0, 0.0, 1.0); n]);
    c.colors = Some((0..n).map(|i| [i as f32 / n as f32, 0.5, 1.0]).collect());
    c.intensities = Some((0..n).map(|i| i as f32 / n as f32).collect());
    c
}

fn mesh() -> TriMesh {
    TriMesh {
        vertices: vec![
            Point3f::new(0.0, 0.0, 0.0),
            Point3f::new(1.0, 0.0, 0.0),
            Point3f::new(0.0, 1.0, 0.0),
            Point3f::new(0.0, 0.0, 1.0),
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        vertex_normals: None,
        vertex_colors: None,
    }
}

/// A RealSense-layout recording of two 8x6 depth frames and one 4x3 color frame, with intrinsics,
/// extrinsics and the Depth Units option: a few kilobytes.
fn small_recording(path: &Path, compression: Compression) -> Result<(), String> {
    let e = |e: cellscan_bag::Error| e.to_string();
    let mut w = RecordingWriter::create(path, compression, 1024).map_err(e)?;
    let id = |sensor: u32, kind: &str| StreamId {
        device: 0,
        sensor,
        kind: kind.into(),
        index: 0,
    };
    let depth = w
        .add_stream(StreamSpec {
            id: id(0, "Depth"),
            encoding: "mono16".into(),
            fps: 30,
            camera: Some(CameraModel::pinhole(8, 6, 7.0, 7.0, 3.5, 2.5)),
            stream_from_reference: Some((0, Iso3::identity())),
        })
        .map_err(e)?;
    let color = w
        .add_stream(StreamSpec {
            id: id(1, "Color"),
            encoding: "rgb8".into(),
            fps: 30,
            camera: Some(CameraModel::pinhole(4, 3, 3.0, 3.0, 1.5, 1.0)),
            stream_from_reference: Some((0, Iso3::translation(-0.015, 0.0, 0.0))),
        })
        .map_err(e)?;
    w.write_option(0, 0, "Depth Units", 0.001, 0).map_err(e)?;
    for k in 0..2u32 {
        let frame = FrameSpec {
            seq: k,
            stamp_ns: 1_000_000_000 + u64::from(k) * 33_333_333,
            bag_time_ns: 2_000_000_000 + u64::from(k) * 33_333_333,
            system_time_ms: Some(1000.0 + f64::from(k) * 33.3),
            depth_units: (k == 1).then_some(0.001),
        };
        let data = (0..48u16).map(|i| 800 + i + k as u16).collect();
        w.write_depth(
            depth,
            &frame,
            &DepthImage {
                width: 8,
                height: 6,
                data,
            },
        )
        .map_err(e)?;
        if k == 0 {
            let rgb = (0..12u8).map(|i| [i, 2 * i, 255 - i]).collect();
            w.write_color(
                color,
                &frame,
                &ColorImage {
                    width: 4,
                    height: 3,
                    rgb,
                },
            )
            .map_err(e)?;
        }
    }
    w.finish().map_err(e)?;
    Ok(())
}

fn put(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    std::fs::write(dir.join(name), text).map_err(|e| format!("{name}: {e}"))
}

const POSES: [&str; 4] = [
    r#"{"matrix": [[1,0,0,0.1],[0,1,0,0.2],[0,0,1,0.3],[0,0,0,1]], "unit": "m"}"#,
    r#"{"translation": [10, 20, 30], "quaternion": [0, 0, 0.7071068, 0.7071068], "unit": "mm"}"#,
    r#"{"xyzrpy": [100, 0, 50, 90, 0, 180], "convention": "kuka", "unit": "mm"}"#,
    "1 0 0 0.1\n0 1 0 0.2\n0 0 1 0.3\n0 0 0 1\n",
];

fn main() -> Result<(), String> {
    let root = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: make_seeds CORPUS_DIR")?,
    );
    let dir = |t: &str| -> Result<PathBuf, String> {
        let d = root.join(t);
        std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
        Ok(d)
    };
    let small = cloud(7);
    for (ext, encodings) in [
        ("ply", &[Encoding::Ascii, Encoding::Binary][..]),
        (
            "pcd",
            &[Encoding::Ascii, Encoding::Binary, Encoding::Compressed][..],
        ),
        ("xyz", &[Encoding::Ascii][..]),
        ("e57", &[Encoding::Binary][..]),
    ] {
        let d = dir(ext)?;
        for (i, enc) in encodings.iter().enumerate() {
            let opts = WriteOptions {
                encoding: *enc,
                unit: None,
            };
            let file = d.join(format!("cloud{i}.{ext}"));
            cellscan_io::write_cloud(&file, &small, &opts).map_err(|e| e.to_string())?;
            let bare = PointCloud::from_positions(small.positions.clone());
            let file = d.join(format!("bare{i}.{ext}"));
            cellscan_io::write_cloud(&file, &bare, &opts).map_err(|e| e.to_string())?;
        }
    }
    // The xyz target's first byte picks the extension: 0 = .xyz, 1 = .csv.
    let d = dir("xyz")?;
    for f in std::fs::read_dir(&d).map_err(|e| e.to_string())? {
        let f = f.map_err(|e| e.to_string())?.path();
        let body = std::fs::read(&f).map_err(|e| e.to_string())?;
        std::fs::write(&f, [&[0u8][..], &body].concat()).map_err(|e| e.to_string())?;
    }
    std::fs::write(
        d.join("csv"),
        "\u{1}x,y,z,r,g,b\n1,2,3,255,0,0\n4,5,6,0,255,0\n",
    )
    .map_err(|e| e.to_string())?;
    for (ext, encodings) in [
        ("ply", &[Encoding::Ascii, Encoding::Binary][..]),
        ("stl", &[Encoding::Ascii, Encoding::Binary][..]),
        ("obj", &[Encoding::Ascii][..]),
    ] {
        let d = dir(ext)?;
        for (i, enc) in encodings.iter().enumerate() {
            let opts = WriteOptions {
                encoding: *enc,
                unit: None,
            };
            let file = d.join(format!("mesh{i}.{ext}"));
            cellscan_io::write_mesh(&file, &mesh(), &opts).map_err(|e| e.to_string())?;
        }
    }
    let d = dir("obj")?;
    put(
        &d,
        "quad.obj",
        "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -2 -3\n",
    )?;
    let d = dir("pose")?;
    for (i, p) in POSES.iter().enumerate() {
        put(&d, &format!("pose{i}"), p)?;
    }
    let d = dir("view_set")?;
    let views = format!(
        r#"{{"unit": "mm", "mount": "eye_in_hand", "flange_from_camera": {},
 "preprocess": {{"voxel": "2mm"}},
 "views": [{{"name": "v0", "cloud": "v0.ply", "base_from_flange": {}}},
           {{"name": "v1", "cloud": "v1.ply", "base_from_flange": {}}}]}}"#,
        POSES[0], POSES[1], POSES[2]
    );
    put(&d, "views.json", &format!("\u{0}{views}"))?;
    put(
        &d,
        "views.toml",
        "\u{1}unit = \"m\"\nworld_from_base = \"world.json\"\n\n[[views]]\nname = \"a\"\ncloud = \"a.pcd\"\nbase_from_flange = { matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]] }\n",
    )?;
    let d = dir("stations")?;
    put(
        &d,
        "stations.json",
        &format!(
            r#"{{"unit": "mm", "mount": "eye_in_hand", "stations": [
 {{"name": "s0", "base_from_flange": {}, "camera_from_target": {}}},
 {{"name": "s1", "base_from_flange": {}, "camera_from_target": null}},
 {{"base_from_flange": "{}", "camera_from_target": {}}}]}}"#,
            POSES[0],
            POSES[1],
            POSES[2],
            POSES[3].replace('\n', "\\n"),
            POSES[1]
        ),
    )?;
    put(
        &d,
        "stations.toml",
        "unit = \"mm\"\nmount = \"eye_to_hand\"\n\n[[stations]]\nname = \"a\"\nbase_from_flange = { translation = [1, 2, 3], quaternion = [0, 0, 0, 1] }\ncamera_from_target = { xyzrpy = [1, 2, 3, 10, 20, 30], convention = \"abb\" }\n",
    )?;
    let d = dir("opencv_yaml")?;
    put(
        &d,
        "pairs.yml",
        "%YAML:1.0\nframe_count: 2\nT1_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0.1, 0., 1., 0., 0.,\n       0., 0., 1., 0., 0., 0., 0., 1. ]\nT2_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\nT1_1: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 0., -1., 0., 0., 1., 0., 0., 0., 0., 0., 1., 0.2, 0., 0., 0., 1. ]\nT2_1: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\nname: \"cell\"\nscale: 1.5e-3\n",
    )?;
    let d = dir("bag")?;
    for (i, compression) in [Compression::None, Compression::Lz4, Compression::Bz2]
        .into_iter()
        .enumerate()
    {
        small_recording(&d.join(format!("rec{i}.bag")), compression)?;
    }
    let d = dir("robot_poses")?;
    put(
        &d,
        "quaternion.csv",
        "# time, x, y, z, qx, qy, qz, qw\ntime,x,y,z,qx,qy,qz,qw\n1702461000.100,0.412,-0.030,0.380,0,0,0.7071068,0.7071068\n1702461000.200,0.413,-0.031,0.381,0,0,0,1\n",
    )?;
    put(
        &d,
        "vendor.csv",
        "time_ms;x;y;z;rx;ry;rz\n1000;412.5;-30.2;380.0;180;0;90\n900;400;0;300;170;10;45\n",
    )?;
    put(
        &d,
        "bare.txt",
        "1 0.1 0.2 0.3 0 0 0\n2 0.1 0.2 0.3 10 20 30\n",
    )?;
    let d = dir("job")?;
    put(
        &d,
        "job.toml",
        "output = \"out\"\n\n[handeye]\nstations = \"pairs.json\"\nmount = \"eye-in-hand\"\nmethod = \"all\"\n\n[filter]\nsteps = [\"--crop-range\", \"0.1m,1.5m\"]\n\n[reconstruct]\nviews = \"viewset.json\"\nargs = [\"--method\", \"cellscan\"]\n\n[calibrate]\ncad = \"cell.stl\"\ncad_unit = \"mm\"\nscan = \"scan.ply\"\nstart = \"global\"\n\n[paint]\nspray_width = \"150mm\"\noverlap = \"auto\"\ntarget_thickness = 50\nrobot = \"dobot\"\n\n[report]\nenabled = true\n",
    )?;
    Ok(())
}
