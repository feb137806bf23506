//! Hand-eye pose pairs in OpenCV FileStorage YAML, as `handeye_calib_camodocal` writes them:
//! `frameCount: N`, then `T1_i` (the robot's base → end-effector transform) and `T2_i` (the camera →
//! marker transform), 4x4 `!!opencv-matrix` each, i = 0..N−1, metres.

use crate::error::CalibError;
use crate::opencv_yaml::{FsNode, parse_opencv_yaml};
use crate::station::Station;
use cellscan_geom::{Iso3, Mat4, iso_from_matrix};
use std::collections::BTreeMap;

/// The `(T1_i, T2_i)` pairs of a FileStorage file, in index order, each checked to be rigid.
///
/// # Errors
/// [`CalibError::Syntax`] for malformed YAML or a matrix that is not 4x4, [`CalibError::Pose`] for a
/// non-rigid matrix (named with its key and line), [`CalibError::MismatchedCounts`] when `T1_*`,
/// `T2_*` and `frameCount` disagree or an index is missing, [`CalibError::Field`] for a file with no
/// pairs at all.
pub fn parse_transform_pairs(text: &str, file: &str) -> Result<Vec<(Iso3, Iso3)>, CalibError> {
    let mut t1: BTreeMap<usize, Iso3> = BTreeMap::new();
    let mut t2: BTreeMap<usize, Iso3> = BTreeMap::new();
    let mut frame_count: Option<(usize, usize)> = None;
    for e in parse_opencv_yaml(text, file)? {
        let syntax = |message: String| CalibError::Syntax {
            file: file.into(),
            line: e.line,
            message,
        };
        if e.key == "frameCount" {
            let FsNode::Scalar(v) = &e.node else {
                return Err(syntax("frameCount must be a number".into()));
            };
            let n = v
                .parse()
                .map_err(|_| syntax(format!("frameCount `{v}` is not a count")))?;
            frame_count = Some((n, e.line));
            continue;
        }
        let (map, index) = match e.key.split_once('_') {
            Some(("T1", i)) => (&mut t1, i),
            Some(("T2", i)) => (&mut t2, i),
            _ => continue,
        };
        let index: usize = index
            .parse()
            .map_err(|_| syntax(format!("`{}`: expected T1_<index> or T2_<index>", e.key)))?;
        let FsNode::Matrix {
            rows: 4,
            cols: 4,
            data,
        } = &e.node
        else {
            return Err(syntax(format!("`{}` must be a 4x4 !!opencv-matrix", e.key)));
        };
        let m = Mat4::from_row_slice(data);
        let pose = iso_from_matrix(&m, &e.key).map_err(|source| CalibError::Pose {
            file: file.into(),
            place: format!("{} (line {})", e.key, e.line),
            source,
        })?;
        map.insert(index, pose);
    }
    let mismatch = |a: &str, na: usize, b: &str, nb: usize| CalibError::MismatchedCounts {
        file: file.into(),
        first_name: a.into(),
        first: na,
        second_name: b.into(),
        second: nb,
    };
    if t1.len() != t2.len() {
        return Err(mismatch("T1_*", t1.len(), "T2_*", t2.len()));
    }
    if t1.is_empty() {
        return Err(CalibError::Field {
            file: file.into(),
            field: "T1_0/T2_0".into(),
            reason: "no transform pairs in the file".into(),
        });
    }
    if let Some((n, _)) = frame_count
        && n != t1.len()
    {
        return Err(mismatch("frameCount", n, "T1_*/T2_*", t1.len()));
    }
    (0..t1.len())
        .map(|i| match (t1.get(&i), t2.get(&i)) {
            (Some(a), Some(b)) => Ok((*a, *b)),
            _ => Err(CalibError::Field {
                file: file.into(),
                field: format!("T1_{i}/T2_{i}"),
                reason: "missing: the indices must run 0..frameCount-1".into(),
            }),
        })
        .collect()
}

/// Stations from camodocal pairs: `T1_i` is `base_from_flange`, `T2_i` is `camera_from_target`
/// (`lookupTransform(base, ee)` and `lookupTransform(camera, marker)` in handeye_calib_camodocal). Its
/// example (marker on the arm tip, camera fixed) is eye-to-hand: [`crate::Mount::EyeToHand`] gives
/// `flange_from_target`, the matrix its `CalibratedTransform.yml` holds.
///
/// # Errors
/// As [`parse_transform_pairs`].
pub fn parse_camodocal_stations(text: &str, file: &str) -> Result<Vec<Station>, CalibError> {
    Ok(parse_transform_pairs(text, file)?
        .into_iter()
        .map(|(t1, t2)| Station {
            base_from_flange: t1,
            camera_from_target: t2,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAIR: &str = "T1_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0.1, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n\
T2_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0., 0., 1., 0., 0.2, 0., 0., 1., 0., 0., 0., 0., 1. ]\n";

    #[test]
    fn one_pair_reads() {
        let text = format!("%YAML:1.0\n---\nframeCount: 1\n{PAIR}");
        let pairs = parse_transform_pairs(&text, "p.yml").unwrap();
        assert_eq!(pairs.len(), 1);
        assert!((pairs[0].0.translation.vector.x - 0.1).abs() < 1e-12);
        assert!((pairs[0].1.translation.vector.y - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_file_without_pairs_is_an_error() {
        for text in [
            "%YAML:1.0\n---\n",
            "%YAML:1.0\n---\nframeCount: 0\n",
            "%YAML:1.0\n---\nframeCount: 1099511627776\n",
        ] {
            let e = parse_transform_pairs(text, "p.yml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("p.yml"), "{e}");
        }
        let claims = format!("%YAML:1.0\n---\nframeCount: 1099511627776\n{PAIR}");
        let e = parse_transform_pairs(&claims, "p.yml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("frameCount"), "{e}");
    }
}
