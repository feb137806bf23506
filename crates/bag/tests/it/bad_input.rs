//! Bad recordings: errors and warnings that name the stream, the chunk or the message; no panics.

use crate::support::{self, Synthetic};
use cellscan_bag::{
    Compression, Error, ExtractOptions, FrameSpec, Recording, RecordingWriter, StreamSpec, extract,
};

fn open_err(path: &std::path::Path) -> String {
    Recording::open(path).unwrap_err().to_string()
}

#[test]
fn no_depth_stream_is_an_error_naming_the_streams() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("color_only.bag");
    let mut w = RecordingWriter::create(&path, Compression::Lz4, 10_000).unwrap();
    let c = w
        .add_stream(StreamSpec {
            id: support::color_id(),
            encoding: "rgb8".into(),
            fps: 30,
            camera: Some(support::color_camera()),
            stream_from_reference: None,
        })
        .unwrap();
    let f = FrameSpec {
        seq: 0,
        stamp_ns: 1,
        bag_time_ns: 1,
        system_time_ms: None,
        depth_units: None,
    };
    w.write_color(c, &f, &support::color_frame(0)).unwrap();
    w.finish().unwrap();
    let mut rec = Recording::open(&path).unwrap();
    let e = extract(
        &mut rec,
        &dir.path().join("out"),
        &ExtractOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("no depth stream") && e.contains("/device_0/sensor_1/Color_0 (1 frames)"),
        "{e}"
    );
}

#[test]
fn missing_intrinsics_name_the_stream_and_topic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no_k.bag");
    support::write(
        &path,
        &Synthetic {
            depth_intrinsics: false,
            ..Synthetic::default()
        },
    );
    let mut rec = Recording::open(&path).unwrap();
    let e = extract(
        &mut rec,
        &dir.path().join("out"),
        &ExtractOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Recording { .. }));
    let e = e.to_string();
    assert!(
        e.contains("/device_0/sensor_0/Depth_0: no intrinsics")
            && e.contains("/device_0/sensor_0/Depth_0/info/camera_info"),
        "{e}"
    );
}

#[test]
fn a_truncated_chunk_is_named_and_an_unindexed_prefix_still_reads() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.bag");
    support::write(&path, &Synthetic::default());
    let bytes = std::fs::read(&path).unwrap();
    let rec = Recording::open(&path).unwrap();
    let chunks = rec.bag().chunks().to_vec();
    drop(rec);
    // Cut in the middle of the fourth chunk: the index is gone, the chunks before it are scanned.
    let cut_at = chunks[3].pos as usize + 40;
    let cut = dir.path().join("cut.bag");
    std::fs::write(&cut, &bytes[..cut_at]).unwrap();
    let rec = Recording::open(&cut).unwrap();
    let w = rec.warnings.join("\n");
    assert!(w.contains("scanned"), "{w}");
    assert!(
        w.contains(&format!("byte {}", chunks[3].pos)) && w.contains("truncated"),
        "{w}"
    );
    // The index intact but a chunk's bytes overwritten: the chunk and its topics are named.
    let mut bad = bytes.clone();
    let at = chunks[2].pos as usize + 120;
    bad[at..at + 16].fill(0xAB);
    let path2 = dir.path().join("corrupt.bag");
    std::fs::write(&path2, &bad).unwrap();
    let e = open_err(&path2);
    assert!(
        e.contains(&format!("byte {}", chunks[2].pos))
            && e.contains("lz4")
            && e.contains("/device_0/sensor_"),
        "{e}"
    );
}

#[test]
fn unknown_compression_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.bag");
    support::write(
        &path,
        &Synthetic {
            compression: Compression::Lz4,
            ..Synthetic::default()
        },
    );
    let bytes = std::fs::read(&path).unwrap();
    let needle = b"compression=lz4";
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .unwrap();
    let mut bad = bytes.clone();
    bad[at + 12..at + 15].copy_from_slice(b"zst");
    std::fs::write(&path, &bad).unwrap();
    let e = open_err(&path);
    assert!(
        e.contains("unknown compression `zst`") && e.contains(&format!("byte {}", at - 16)),
        "{e}"
    );
}

#[test]
fn timestamps_out_of_order_are_warned_about_and_sorted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.bag");
    let mut w = RecordingWriter::create(&path, Compression::Bz2, 10_000).unwrap();
    let d = w
        .add_stream(StreamSpec {
            id: support::depth_id(),
            encoding: "Z16".into(),
            fps: 30,
            camera: Some(support::depth_camera()),
            stream_from_reference: None,
        })
        .unwrap();
    for (k, stamp) in [(0u32, 100u64), (1, 200), (2, 150), (3, 300)] {
        let f = FrameSpec {
            seq: k,
            stamp_ns: stamp * 1_000_000,
            bag_time_ns: u64::from(k) * 1_000_000,
            system_time_ms: None,
            depth_units: Some(0.001),
        };
        w.write_depth(d, &f, &support::depth_frame(k as usize, 0.001))
            .unwrap();
    }
    w.finish().unwrap();
    let rec = Recording::open(&path).unwrap();
    let w = rec.warnings.join("\n");
    assert!(
        w.contains("/device_0/sensor_0/Depth_0/image/data: frame seq 2")
            && w.contains("before the previous frame"),
        "{w}"
    );
    let seqs: Vec<u32> = rec.streams[0].frames.iter().map(|f| f.seq).collect();
    assert_eq!(seqs, vec![0, 2, 1, 3]);
    assert_eq!(rec.depth_scale(0, 0), Some(0.001));
}

#[test]
fn garbage_and_other_formats_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes, what) in [
        ("a.bag", b"PK\x03\x04 not a bag".to_vec(), "not a ROS bag"),
        (
            "b.bag",
            b"#ROSBAG V1.2\n".to_vec(),
            "format 1.2 is not supported",
        ),
        (
            "c.bag",
            b"#ROSBAG V2.0\n\xff\xff\xff\x7f".to_vec(),
            "byte 13",
        ),
        ("d.bag", Vec::new(), "not a ROS bag"),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = open_err(&p);
        assert!(e.contains(what), "{name}: {e}");
    }
}

/// Found by the `robot_poses` fuzz target: a line of only separators (`,`) after blank lines
/// indexed an empty field list. Every checked-in fuzz input must be an error naming its line, not a panic.
#[test]
fn fuzz_found_pose_logs_are_errors() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzz");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if !path
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("robot_poses")
        {
            continue;
        }
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        for convention in [None, Some("dobot")] {
            let (line, reason) = cellscan_bag::RobotPoses::parse(
                &text,
                convention,
                cellscan_geom::LengthUnit::Millimetre,
            )
            .unwrap_err();
            assert!(line >= 1 && !reason.is_empty(), "{}", path.display());
        }
        seen += 1;
    }
    assert!(seen >= 1, "no robot_poses inputs in {dir}");
}
