//! Pose files and camera trajectories on disk: the parsing itself is cellscan-geom's.

use crate::{Error, Place, write_atomic};
use cellscan_geom::{
    Iso3, LengthUnit, Mat4, PoseError, PoseFile, format_pose_json, iso_from_matrix, parse_pose,
};
use std::io::Write;
use std::path::Path;

fn pose_error(path: &Path, e: &PoseError) -> Error {
    let place = match e {
        PoseError::Json { line, .. } | PoseError::Token { line, .. } => Place::Line(*line),
        PoseError::Field { field, .. } => Place::Section(field.clone()),
        _ => Place::Section("pose".into()),
    };
    Error::parse(path, place, e.to_string())
}

/// Reads a pose file in any form cellscan-geom's `parse_pose` takes, with its declared unit.
///
/// # Errors
/// [`Error::Io`], and [`Error::Parse`] naming the line or the JSON field.
pub fn read_pose_file(path: &Path) -> Result<PoseFile, Error> {
    let text = crate::read_text_file(path)?;
    parse_pose(&text).map_err(|e| pose_error(path, &e))
}

/// Reads a pose file as a transform in metres (a file without a `"unit"` is taken as metres).
///
/// # Errors
/// As [`read_pose_file`].
pub fn read_pose(path: &Path) -> Result<Iso3, Error> {
    Ok(read_pose_file(path)?.in_metres(LengthUnit::Metre))
}

/// Writes `a_from_b` as the canonical JSON pose file (row-major `"matrix"`, metres), atomically.
///
/// # Errors
/// [`Error::Io`].
pub fn write_pose(path: &Path, a_from_b: &Iso3) -> Result<(), Error> {
    let text = format_pose_json(a_from_b, None);
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// Reads a Redwood / Open3D `.log` trajectory: per frame a line `i j n` and a 4x4 row-major matrix,
/// the frame's camera-to-world pose (`world_from_camera`). Poses are returned in file order.
///
/// # Errors
/// [`Error::Io`], and [`Error::Parse`] naming the line of a bad number, a short record or a matrix
/// that is not rigid.
pub fn read_trajectory_log(path: &Path) -> Result<Vec<Iso3>, Error> {
    let text = crate::read_text_file(path)?;
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
        .collect();
    let bad = |line: usize, m: String| Error::parse(path, Place::Line(line), m);
    let numbers = |line: usize, l: &str, n: usize| -> Result<Vec<f64>, Error> {
        let v: Vec<f64> = l
            .split_ascii_whitespace()
            .map(|w| {
                w.parse::<f64>()
                    .map_err(|_| bad(line, format!("`{w}` is not a number")))
            })
            .collect::<Result<_, _>>()?;
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(bad(
                line,
                format!("expected {n} finite numbers, found `{l}`"),
            ));
        }
        Ok(v)
    };
    let mut poses = Vec::with_capacity(lines.len() / 5);
    for record in lines.chunks(5) {
        let (head, _) = record[0];
        if record.len() < 5 {
            return Err(bad(
                head,
                "the file ends inside a record (`i j n` and 4 matrix rows)".into(),
            ));
        }
        numbers(head, record[0].1, 3)?;
        let mut m = Mat4::zeros();
        for (r, &(line, l)) in record[1..].iter().enumerate() {
            for (c, x) in numbers(line, l, 4)?.into_iter().enumerate() {
                m[(r, c)] = x;
            }
        }
        let pose = iso_from_matrix(&m, "matrix").map_err(|e| bad(record[1].0, e.to_string()))?;
        poses.push(pose);
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_log_and_its_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.log");
        let good = "0 0 1\n1 0 0 0.5\n0 1 0 0\n0 0 1 0\n0 0 0 1\n\n1 1 2\n0 -1 0 0\n1 0 0 0\n0 0 1 2\n0 0 0 1\n";
        std::fs::write(&path, good).unwrap();
        let poses = read_trajectory_log(&path).unwrap();
        assert_eq!(poses.len(), 2);
        assert_eq!(poses[0].translation.vector.x, 0.5);
        assert!(
            (poses[1] * cellscan_geom::Point3::new(1.0, 0.0, 0.0)
                - cellscan_geom::Point3::new(0.0, 1.0, 2.0))
            .norm()
                < 1e-12
        );
        for (text, what) in [
            (&good[..50], "line 7: the file ends inside a record"),
            (
                &good.replace("0 1 0 0\n", "0 1 0 x\n")[..],
                "line 3: `x` is not a number",
            ),
            (&good.replace("0 0 1 2\n", "0 0 3 2\n")[..], "line 8"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = read_trajectory_log(&path).unwrap_err().to_string();
            assert!(e.contains("t.log") && e.contains(what), "{e}");
        }
    }

    #[test]
    fn pose_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        let pose = Iso3::new(
            cellscan_geom::Vec3::new(0.1, -2.0, 1.0 / 3.0),
            cellscan_geom::Vec3::new(0.3, -0.2, 1.1),
        );
        write_pose(&path, &pose).unwrap();
        let back = read_pose(&path).unwrap();
        assert!((back.to_homogeneous() - pose.to_homogeneous()).abs().max() < 1e-15);
        std::fs::write(&path, "{\"matrix\": [[1, 0, 0, 0]]}").unwrap();
        let e = read_pose(&path).unwrap_err().to_string();
        assert!(e.contains("p.json") && e.contains("matrix"), "{e}");
    }
}
