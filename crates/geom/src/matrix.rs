//! Homogeneous 4x4 matrices: the rigidity check, and the bare text form (16 numbers, row-major).

use crate::error::PoseError;
use crate::types::{Iso3, Mat3, Mat4, Quat, Rot3};
use nalgebra::Translation3;
use std::fmt::Write as _;

/// Largest allowed `max |RᵀR − I|` of a matrix's rotation part (text files often keep 6 digits).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-4;
/// Largest allowed deviation of a matrix's bottom row from `0 0 0 1`.
pub const BOTTOM_ROW_TOLERANCE: f64 = 1e-6;

/// The rigid transform of a 4x4 homogeneous matrix, after checking that it is one.
///
/// The rotation part must be orthonormal within [`ORTHONORMAL_TOLERANCE`] with det = +1, and the bottom
/// row `0 0 0 1` within [`BOTTOM_ROW_TOLERANCE`]; the rotation is then snapped to the nearest quaternion.
/// `place` names where the matrix came from, for the error (e.g. `trajectory.log line 5`).
///
/// # Errors
/// [`PoseError::NotRigid`] saying which condition failed and by how much.
pub fn iso_from_matrix(m: &Mat4, place: &str) -> Result<Iso3, PoseError> {
    let not_rigid = |reason: String| PoseError::NotRigid {
        place: place.to_string(),
        reason,
    };
    if let Some(i) = m.iter().position(|x| !x.is_finite()) {
        // nalgebra is column-major: index i is (row i % 4, column i / 4).
        return Err(not_rigid(format!(
            "entry ({}, {}) is {}",
            i % 4,
            i / 4,
            m[i]
        )));
    }
    let bottom = m.row(3);
    let dev = (0..4)
        .map(|j| (bottom[j] - if j == 3 { 1.0 } else { 0.0 }).abs())
        .fold(0.0, f64::max);
    if dev > BOTTOM_ROW_TOLERANCE {
        return Err(not_rigid(format!(
            "bottom row is [{} {} {} {}], expected [0 0 0 1]",
            bottom[0], bottom[1], bottom[2], bottom[3]
        )));
    }
    let r: Mat3 = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (r.transpose() * r - Mat3::identity()).abs().max();
    if err > ORTHONORMAL_TOLERANCE {
        return Err(not_rigid(format!(
            "the rotation part is not orthonormal: max |RᵀR − I| = {err:.3e} (tolerance {ORTHONORMAL_TOLERANCE:e}; \
             a scaled or sheared matrix?)"
        )));
    }
    let det = r.determinant();
    if det < 0.0 {
        return Err(not_rigid(format!(
            "det(R) = {det:.6}: a reflection, not a rotation (det must be +1)"
        )));
    }
    // Within tolerance, but not exactly orthonormal: normalize the quaternion it gives.
    let q = Quat::new_normalize(
        *Quat::from_rotation_matrix(&Rot3::from_matrix_unchecked(r)).quaternion(),
    );
    let t = m.fixed_view::<3, 1>(0, 3).into_owned();
    Ok(Iso3::from_parts(Translation3::from(t), q))
}

/// Formats a transform as a bare text matrix: 4 lines of 4 space-separated numbers.
pub fn format_pose_text(a_from_b: &Iso3) -> String {
    let m = a_from_b.to_homogeneous();
    let mut s = String::new();
    for i in 0..4 {
        let row: Vec<String> = (0..4).map(|j| number(m[(i, j)])).collect();
        let _ = writeln!(s, "{}", row.join(" "));
    }
    s
}

/// A finite number in its shortest round-trip form (`1.0`, `-0.25`, `1e-20`), `null` otherwise.
pub(crate) fn number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".to_string()
    }
}

/// The 16 numbers of a bare text matrix, row-major, with the line and column of any bad token.
pub(crate) fn parse_text_matrix(text: &str) -> Result<Mat4, PoseError> {
    let mut values = Vec::with_capacity(16);
    for (line_no, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("");
        // (byte offset, column in characters) of the token being read: slicing by byte offset keeps
        // a long line linear (a million tokens on one line is an error in milliseconds).
        let mut start = None;
        let chars = content
            .char_indices()
            .chain(std::iter::once((content.len(), ' ')));
        for (col, (byte, ch)) in chars.enumerate() {
            let sep = ch.is_whitespace() || matches!(ch, ',' | ';' | '[' | ']');
            match (sep, start) {
                (false, None) => start = Some((byte, col)),
                (true, Some((b, s))) => {
                    let token = &content[b..byte];
                    let bad = |reason: &str| PoseError::Token {
                        line: line_no + 1,
                        column: s + 1,
                        token: token.to_string(),
                        reason: reason.to_string(),
                    };
                    let x: f64 = token.parse().map_err(|_| bad("is not a number"))?;
                    if !x.is_finite() {
                        return Err(bad("is not finite"));
                    }
                    values.push(x);
                    start = None;
                }
                _ => {}
            }
        }
    }
    if values.len() != 16 {
        return Err(PoseError::TokenCount {
            found: values.len(),
        });
    }
    Ok(Mat4::from_row_slice(&values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_pose;

    #[test]
    fn rejects_non_rigid_matrices_saying_why() {
        let cases = [
            ("0 0 0 1", "1 0 0 0 0 1 0 0 0 0 1 0", "bottom row"),
            ("0 0 0 1", "2 0 0 0 0 2 0 0 0 0 2 0", "not orthonormal"),
            ("0 0 0 1", "1 0 0 0 0 1 0 0 0 0 -1 0", "reflection"),
            ("0 0 0 1", "1 0.1 0 0 0 1 0 0 0 0 1 0", "not orthonormal"),
        ];
        for (i, (bottom, top, want)) in cases.iter().enumerate() {
            let text = if i == 0 {
                format!("{top} 0 0 1 1")
            } else {
                format!("{top} {bottom}")
            };
            let err = parse_pose(&text).unwrap_err();
            assert!(matches!(err, PoseError::NotRigid { .. }), "{err:?}");
            assert!(err.to_string().contains(want), "{err}");
        }
        // Six printed digits of a real rotation are accepted and snapped to a rotation.
        let c = 0.3f64.cos();
        let s = 0.3f64.sin();
        let text = format!("{c:.6} {:.6} 0 0\n{s:.6} {c:.6} 0 0\n0 0 1 0\n0 0 0 1", -s);
        let t = parse_pose(&text).unwrap().a_from_b;
        assert!((t.rotation.angle() - 0.3).abs() < 1e-6);
        assert!((t.rotation.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn text_errors_name_the_line_and_column() {
        match parse_pose("1 0 0 0\n0 1 0 0\n0 0 1 nan\n0 0 0 1").unwrap_err() {
            PoseError::Token {
                line,
                column,
                token,
                ..
            } => {
                assert_eq!((line, column, token.as_str()), (3, 7, "nan"));
            }
            other => panic!("{other:?}"),
        }
        match parse_pose("1 0 0 0\n0 1 0 0\n0, 0, 1x, 0\n0 0 0 1").unwrap_err() {
            PoseError::Token { line, column, .. } => assert_eq!((line, column), (3, 7)),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            parse_pose("1 0 0 0 1").unwrap_err(),
            PoseError::TokenCount { found: 5 }
        );
        assert_eq!(
            parse_pose("").unwrap_err(),
            PoseError::TokenCount { found: 0 }
        );
    }
}
