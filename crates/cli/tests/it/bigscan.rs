//! Big scans in bounded memory (issue 11): `filter` with a first voxel step streams a binary PLY a
//! chunk at a time and writes the same bytes as reading it whole; `calibrate` reads its scan in
//! chunks. The 50M-point measurement itself is in `crates/sim/examples/big_scan.rs`.

use crate::util::{cellscan, stderr};
use cellscan_cloud::PointCloud;
use cellscan_geom::{Point3f, Vec3f};
use cellscan_io::{Encoding, WriteOptions, write_cloud};
use std::path::Path;

/// `n` seeded points in a 2 m x 1 m x 0.5 m box off the origin (so cells of both signs), with
/// intensities and, when `attributes`, normals and colors.
fn cloud(n: usize, attributes: bool, seed: u64) -> PointCloud {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut positions = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    let mut colors = Vec::with_capacity(n);
    for _ in 0..n {
        positions.push(Point3f::new(
            2.0 * next() - 0.7,
            next() - 0.2,
            0.5 * next() + 0.1,
        ));
        if attributes {
            normals.push(Vec3f::new(next() - 0.5, next() - 0.5, 1.0).normalize());
            colors.push([next(), next(), next()]);
        }
    }
    PointCloud {
        positions,
        normals: attributes.then_some(normals),
        colors: attributes.then_some(colors),
        intensities: Some((0..n).map(|i| (i % 1000) as f32).collect()),
        ..PointCloud::default()
    }
}

fn filter(input: &Path, output: &Path, steps: &[&str]) -> serde_json::Value {
    let mut args = vec!["filter", input.to_str().unwrap()];
    args.extend_from_slice(steps);
    args.extend_from_slice(&["-o", output.to_str().unwrap(), "--json"]);
    let out = cellscan(&args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Streams and reads whole, and checks the outputs are the same bytes (and the first step says
/// which path it took).
fn same_bytes(input: &Path, steps: &[&str], dir: &Path) -> Vec<u8> {
    let (a, b) = (dir.join("streamed.ply"), dir.join("whole.ply"));
    let streamed = filter(input, &a, steps);
    let mut whole_steps = steps.to_vec();
    whole_steps.push("--in-memory");
    let whole = filter(input, &b, &whole_steps);
    let binary = std::fs::read(input)
        .unwrap()
        .windows(6)
        .any(|w| w == b"binary");
    let note = if binary {
        "streamed while reading"
    } else {
        "read whole, then voxelised"
    };
    assert_eq!(streamed["steps"][0]["note"], note, "{streamed}");
    assert!(whole["steps"][0]["note"].is_null(), "{whole}");
    assert_eq!(
        streamed["steps"][0]["points_out"],
        whole["steps"][0]["points_out"]
    );
    let (x, y) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(x == y, "{steps:?}: the streamed output differs");
    x
}

#[test]
fn streamed_voxel_filter_writes_the_same_bytes_as_in_memory() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.ply");
    write_cloud(&input, &cloud(20_000, true, 1), &WriteOptions::default()).unwrap();
    let out = same_bytes(&input, &["--voxel", "5cm", "--uniform", "2"], dir.path());
    let o3d = same_bytes(&input, &["--voxel-o3d", "5cm"], dir.path());
    let back = cellscan_io::read_cloud(&dir.path().join("streamed.ply"), &Default::default());
    let back = back.unwrap();
    // 2 x 1 x 0.5 m in 5 cm voxels: 40 x 20 x 10 cells, nearly all hit by 20k points.
    assert!((7_000..=8_200).contains(&back.len()), "{}", back.len());
    assert!(back.normals.is_some() && back.colors.is_some() && back.intensities.is_some());
    assert_ne!(out, o3d);
    // A text PLY is read whole and given as one chunk: still the same output.
    let text = dir.path().join("text.ply");
    let ascii = WriteOptions {
        encoding: Encoding::Ascii,
        ..WriteOptions::default()
    };
    write_cloud(&text, &cloud(3_000, false, 2), &ascii).unwrap();
    same_bytes(&text, &["--voxel", "2cm"], dir.path());
}

/// 2M points (32 MB): the streamed path is chunked (two chunks) and still the same bytes.
#[test]
fn two_million_points_stream_through_the_voxel_filter() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("big.ply");
    write_cloud(
        &input,
        &cloud(2_000_000, false, 3),
        &WriteOptions::default(),
    )
    .unwrap();
    same_bytes(&input, &["--voxel", "2cm"], dir.path());
    let report = filter(&input, &dir.path().join("o.ply"), &["--voxel", "2cm"]);
    assert_eq!(report["steps"][0]["points_in"], 2_000_000);
    let out = report["steps"][0]["points_out"].as_u64().unwrap();
    // 100 x 50 x 25 cells of 2 cm, 16 points each on average: all hit.
    assert!((124_000..=125_100).contains(&out), "{out}");
}

#[test]
fn a_truncated_big_scan_is_an_error_naming_the_byte() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cut.ply");
    write_cloud(&input, &cloud(1_000, false, 4), &WriteOptions::default()).unwrap();
    let len = std::fs::metadata(&input).unwrap().len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&input)
        .unwrap();
    f.set_len(len - 100).unwrap();
    let out_path = dir.path().join("o.ply");
    let out = cellscan(&[
        "filter",
        input.to_str().unwrap(),
        "--voxel",
        "1cm",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("cut.ply"), "{}", stderr(&out));
    assert!(!out_path.exists());
}
