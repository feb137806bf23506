//! The paint path file of a job folder: `{"passes": [[{"position": [x, y, z], ...}, ...], ...]}`.

use crate::{Error, PathVertex};
use cellscan_geom::Point3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A paint path as a job writes it (metres).
/// Other fields (`cellscan paint`'s `frame`, `thickness` summary, ...) are not needed to draw it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PathFile {
    /// Passes in painting order, each a list of waypoints.
    pub passes: Vec<Vec<PathFileVertex>>,
}

/// One waypoint of a [`PathFile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathFileVertex {
    /// Nozzle position, metres.
    pub position: [f64; 3],
    /// Spray axis (unit, pointing at the surface); not drawn, kept for other readers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool_z: Option<[f64; 3]>,
    /// Gun on (default true).
    #[serde(default = "yes")]
    pub spray: bool,
    /// Speed in m/s; not drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

fn yes() -> bool {
    true
}

impl PathFile {
    /// The passes as [`PathVertex`] lists, for [`crate::Report::add_path_layer`].
    pub fn to_passes(&self) -> Vec<Vec<PathVertex>> {
        self.passes
            .iter()
            .map(|pass| {
                pass.iter()
                    .map(|v| PathVertex {
                        position: Point3::from(v.position),
                        spray: v.spray,
                    })
                    .collect()
            })
            .collect()
    }
}

/// Reads a [`PathFile`].
///
/// # Errors
/// [`Error::Io`] when it cannot be read, [`Error::Json`] with serde's line and column when it is
/// malformed or a coordinate is not finite.
pub fn read_path_file(path: &Path) -> Result<PathFile, Error> {
    let text = cellscan_io::read_text_file(path)?;
    let file: PathFile = serde_json::from_str(&text).map_err(|e| Error::Json {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    for (p, pass) in file.passes.iter().enumerate() {
        for (i, v) in pass.iter().enumerate() {
            if !v.position.iter().all(|c| c.is_finite()) {
                return Err(Error::Json {
                    path: path.to_path_buf(),
                    message: format!("passes[{p}][{i}].position is not finite"),
                });
            }
        }
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_documented_form() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("path.json");
        std::fs::write(
            &path,
            r#"{"passes": [[{"position": [0, 0, 0.1], "tool_z": [0, 0, -1], "spray": true, "speed": 0.3},
                            {"position": [1, 0, 0.1], "spray": false}], [{"position": [1, 1, 0.1]}]]}"#,
        )
        .unwrap();
        let file = read_path_file(&path).unwrap();
        let passes = file.to_passes();
        assert_eq!(passes.len(), 2);
        assert!(passes[0][0].spray && !passes[0][1].spray && passes[1][0].spray);
        assert_eq!(passes[0][1].position, Point3::new(1.0, 0.0, 0.1));
        std::fs::write(&path, r#"{"passes": [[{"position": [0, 0]}]]}"#).unwrap();
        let err = read_path_file(&path).unwrap_err().to_string();
        assert!(err.contains("path.json") && err.contains("line 1"), "{err}");
        // `cellscan paint` writes more than the passes (the frame, the thickness summary).
        std::fs::write(
            &path,
            r#"{"passes": [], "frame": "model", "thickness": {"mean": 40.0}}"#,
        )
        .unwrap();
        assert!(read_path_file(&path).unwrap().passes.is_empty());
        assert!(read_path_file(&dir.path().join("none.json")).is_err());
    }
}
