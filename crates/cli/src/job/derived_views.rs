//! The view set the reconstruction stage reads when earlier stages changed it: the hand-eye stage's
//! answer in place of the file's own, and the filter stage's cleaned clouds in place of the views.
//!
//! The user's file is never rewritten: a copy goes into the job's output folder, with every
//! relative path made absolute so that it still names the same files from there.

use anyhow::Result;
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// A view set parsed as a tree (JSON, or TOML by extension), with its folder.
pub struct ViewSetTree {
    /// The parsed file.
    pub root: Value,
    dir: PathBuf,
}

impl ViewSetTree {
    /// Reads `file`.
    ///
    /// # Errors
    /// It cannot be read or parsed, or has no `views` list.
    pub fn load(file: &Path) -> Result<Self> {
        let text = cellscan_io::read_text_file(file)?;
        let is_toml = file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        let root: Value = if is_toml {
            toml::from_str(&text)
                .map_err(|e| crate::exit::BadInput(format!("{}: {e}", file.display())))?
        } else {
            serde_json::from_str(&text)
                .map_err(|e| crate::exit::BadInput(format!("{}: {e}", file.display())))?
        };
        if !root.get("views").is_some_and(Value::is_array) {
            return Err(
                crate::exit::BadInput(format!("{}: no `views` list", file.display())).into(),
            );
        }
        let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut tree = Self { root, dir };
        let dir = tree.dir.clone();
        absolutise(&mut tree.root, &dir);
        Ok(tree)
    }

    /// The views, in order.
    pub fn views(&self) -> &[Value] {
        self.root["views"].as_array().map_or(&[], Vec::as_slice)
    }

    /// A file name for view `i`: its `name` when it is a plain one, else `view_<i>`.
    pub fn view_stem(&self, i: usize) -> String {
        match self.views()[i].get("name").and_then(Value::as_str) {
            Some(n)
                if !n.is_empty()
                    && n.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_-".contains(c)) =>
            {
                n.to_string()
            }
            _ => format!("view_{i:03}"),
        }
    }

    /// Sets the rig's hand-eye transform (`flange_from_camera` or `base_from_camera`) to `matrix`,
    /// given in `unit`.
    pub fn set_hand_eye(&mut self, key: &str, matrix: &Value, unit: &str) {
        if let Some(root) = self.root.as_object_mut() {
            let mut pose = Map::new();
            pose.insert("matrix".into(), matrix.clone());
            pose.insert("unit".into(), Value::String(unit.into()));
            root.insert(key.into(), Value::Object(pose));
        }
    }

    /// Points view `i` at a cleaned cloud file (metres), dropping its depth-image source.
    pub fn set_cloud(&mut self, i: usize, cloud: &Path) {
        if let Some(view) = self.root["views"].get_mut(i).and_then(Value::as_object_mut) {
            for key in ["depth", "intrinsics", "color", "depth_scale"] {
                view.remove(key);
            }
            view.insert(
                "cloud".into(),
                Value::String(cloud.to_string_lossy().into_owned()),
            );
        }
    }

    /// Writes the tree as JSON, atomically.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, file: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(&self.root)?;
        cellscan_io::write_atomic(file, |w| std::io::Write::write_all(w, text.as_bytes()))?;
        Ok(())
    }
}

/// Makes every string that names an existing file relative to `dir` absolute.
fn absolutise(v: &mut Value, dir: &Path) {
    match v {
        Value::String(s) => {
            let p = Path::new(s.as_str());
            if p.is_relative() && dir.join(p).is_file() {
                let abs = std::path::absolute(dir.join(p)).unwrap_or_else(|_| dir.join(p));
                *s = abs.to_string_lossy().into_owned();
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| absolutise(x, dir)),
        Value::Object(m) => m.values_mut().for_each(|x| absolutise(x, dir)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_become_absolute_and_hand_eye_and_clouds_are_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("v0.ply"), "x").unwrap();
        std::fs::write(d.join("d1.png"), "x").unwrap();
        let set = d.join("set.json");
        std::fs::write(
            &set,
            r#"{"unit": "m", "views": [{"cloud": "v0.ply", "name": "front"}, {"depth": "d1.png", "intrinsics": "cam.json"}]}"#,
        )
        .unwrap();
        let mut tree = ViewSetTree::load(&set).unwrap();
        let abs = std::path::absolute(d.join("v0.ply")).unwrap();
        assert_eq!(tree.views()[0]["cloud"], abs.to_string_lossy().as_ref());
        assert_eq!(
            tree.views()[1]["intrinsics"],
            "cam.json",
            "a missing file stays as written"
        );
        assert_eq!(tree.view_stem(0), "front");
        assert_eq!(tree.view_stem(1), "view_001");
        tree.set_hand_eye(
            "flange_from_camera",
            &serde_json::json!([[1, 0, 0, 0]]),
            "mm",
        );
        tree.set_cloud(1, Path::new("/tmp/clean.ply"));
        assert_eq!(tree.root["flange_from_camera"]["unit"], "mm");
        assert_eq!(tree.views()[1]["cloud"], "/tmp/clean.ply");
        assert!(tree.views()[1].get("depth").is_none());
    }

    #[test]
    fn a_set_without_views_is_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let set = dir.path().join("set.json");
        std::fs::write(&set, r#"{"unit": "m"}"#).unwrap();
        let err = ViewSetTree::load(&set).err().unwrap();
        assert!(err.to_string().contains("views"), "{err}");
    }
}
