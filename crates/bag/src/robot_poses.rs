//! A robot pose log: one timestamped pose per line (CSV, semicolons, tabs or spaces).
//!
//! ```text
//! # time, x, y, z, qx, qy, qz, qw          quaternion form (any unit for x y z: see `unit`)
//! time,x,y,z,qx,qy,qz,qw
//! 1702461000.100,0.412,-0.030,0.380,0,0,0.7071068,0.7071068
//! # or the vendor form, with the convention given by the caller (dobot, kuka, abb, ur, Euler orders):
//! time,x,y,z,rx,ry,rz
//! 1702461000.100,412.5,-30.2,380.0,180,0,90
//! ```
//!
//! The first line that is not a comment (`#`) is a header when its first field is not a number.
//! Header names (case-insensitive): the time is `time`, `timestamp`, `stamp` or `t` (seconds),
//! `time_ms` (milliseconds) or `time_ns` (nanoseconds), and must be the first column; then `x y z`
//! and `qx qy qz qw` (quaternion, scalar last) or three angles (`rx ry rz`, `a b c`, `roll pitch yaw`).
//! Without a header, 8 columns are `time x y z qx qy qz qw` and 7 columns `time x y z` + 3 angles.
//! The poses are `base_from_flange` (or whatever frame the caller says), converted to metres.

use cellscan_geom::{Iso3, LengthUnit, parse_pose};

/// Timestamped poses, sorted by time.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPoses {
    /// Times, seconds, ascending.
    pub times_s: Vec<f64>,
    /// The poses, metres.
    pub poses: Vec<Iso3>,
    /// The line each pose came from (1-based).
    pub lines: Vec<usize>,
}

fn split(line: &str) -> Vec<&str> {
    line.split([',', ';', '\t', ' '])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

impl RobotPoses {
    /// Parses a pose log; `convention` names the angle convention of three-angle rows (e.g. `dobot`),
    /// `unit` the unit of `x y z`. `Err` is `(line, reason)`.
    ///
    /// # Errors
    /// A row with the wrong number of fields, a field that is not a number, a bad rotation, no rows.
    pub fn parse(
        text: &str,
        convention: Option<&str>,
        unit: LengthUnit,
    ) -> Result<Self, (usize, String)> {
        let mut rows: Vec<(f64, Iso3, usize)> = Vec::new();
        let mut time_scale = 1.0;
        let mut quaternion: Option<bool> = None;
        let mut seen_first = false;
        for (k, raw) in text.lines().enumerate() {
            let line_no = k + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields = split(line);
            if fields.is_empty() {
                return Err((
                    line_no,
                    format!("`{line}` holds only separators, no fields"),
                ));
            }
            if !seen_first {
                seen_first = true;
                if fields[0].parse::<f64>().is_err() {
                    let names: Vec<String> =
                        fields.iter().map(|f| f.to_ascii_lowercase()).collect();
                    time_scale = match names[0].as_str() {
                        "time" | "timestamp" | "stamp" | "t" | "time_s" => 1.0,
                        "time_ms" => 1e-3,
                        "time_ns" => 1e-9,
                        other => {
                            return Err((
                                line_no,
                                format!(
                                    "the first column is `{other}`: expected the time (time, timestamp, time_ms or time_ns)"
                                ),
                            ));
                        }
                    };
                    quaternion = Some(match names.len() {
                        8 if names[4..] == ["qx", "qy", "qz", "qw"] => true,
                        7 => false,
                        n => {
                            return Err((
                                line_no,
                                format!(
                                    "{n} columns: expected time,x,y,z,qx,qy,qz,qw or time,x,y,z + 3 angles"
                                ),
                            ));
                        }
                    });
                    continue;
                }
            }
            let values = fields
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    f.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            (line_no, format!("field {} (`{f}`) is not a number", i + 1))
                        })
                })
                .collect::<Result<Vec<f64>, _>>()?;
            let quat = match (quaternion, values.len()) {
                (Some(q), n) if n == if q { 8 } else { 7 } => q,
                (None, 8) => true,
                (None, 7) => false,
                (_, n) => {
                    return Err((
                        line_no,
                        format!(
                            "{n} fields: expected {}",
                            match quaternion {
                                Some(true) => "8 (time x y z qx qy qz qw)".to_string(),
                                Some(false) => "7 (time x y z and 3 angles)".to_string(),
                                None => "8 (time x y z qx qy qz qw) or 7 (time x y z and 3 angles)"
                                    .to_string(),
                            }
                        ),
                    ));
                }
            };
            let p = &values[1..];
            let json = if quat {
                format!(
                    r#"{{"translation": [{}, {}, {}], "quaternion": [{}, {}, {}, {}]}}"#,
                    p[0], p[1], p[2], p[3], p[4], p[5], p[6]
                )
            } else {
                let conv = convention.ok_or_else(|| {
                    (
                        line_no,
                        "three angles need their convention (e.g. dobot, kuka, abb, ur)"
                            .to_string(),
                    )
                })?;
                format!(
                    r#"{{"xyzrpy": [{}, {}, {}, {}, {}, {}], "convention": "{conv}"}}"#,
                    p[0], p[1], p[2], p[3], p[4], p[5]
                )
            };
            let pose = parse_pose(&json).map_err(|e| (line_no, e.to_string()))?;
            rows.push((values[0] * time_scale, pose.in_metres(unit), line_no));
        }
        if rows.is_empty() {
            return Err((1, "no poses".into()));
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self {
            times_s: rows.iter().map(|r| r.0).collect(),
            poses: rows.iter().map(|r| r.1).collect(),
            lines: rows.iter().map(|r| r.2).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_and_errors_with_lines() {
        let q = "# log\ntime,x,y,z,qx,qy,qz,qw\n2.0,0.1,0.2,0.3,0,0,0,1\n1.0,0,0,1,0,0,0.7071068,0.7071068\n";
        let p = RobotPoses::parse(q, None, LengthUnit::Metre).unwrap();
        assert_eq!(p.times_s, vec![1.0, 2.0]);
        assert_eq!(p.lines, vec![4, 3]);
        assert!((p.poses[1].translation.vector.y - 0.2).abs() < 1e-12);
        let e = "time_ms x y z rx ry rz\n1500 412.5 -30.2 380 180 0 90\n";
        let p = RobotPoses::parse(e, Some("dobot"), LengthUnit::Millimetre).unwrap();
        assert_eq!(p.times_s, vec![1.5]);
        assert!((p.poses[0].translation.vector.x - 0.4125).abs() < 1e-12);
        let bare = "1.0;0;0;0;0;0;0;1\n";
        assert_eq!(
            RobotPoses::parse(bare, None, LengthUnit::Metre)
                .unwrap()
                .poses
                .len(),
            1
        );
        for (text, line, what) in [
            ("time,x,y,z,qx,qy,qz,qw\n1,2,3\n", 2, "3 fields"),
            ("time,x,y,z,qx,qy,qz,qw\n1,0,0,0,0,0,0,abc\n", 2, "field 8"),
            ("1,0,0,0,90,0,0\n", 1, "convention"),
            ("frame,x,y,z,qx,qy,qz,qw\n", 1, "expected the time"),
            ("# nothing\n", 1, "no poses"),
        ] {
            let (l, m) = RobotPoses::parse(text, None, LengthUnit::Metre).unwrap_err();
            assert_eq!(l, line, "{text}: {m}");
            assert!(m.contains(what), "{text}: {m}");
        }
    }
}
