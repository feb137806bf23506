//! How far an unfinished stage got: the command lines that completed, so that a resumed stage
//! re-runs only the ones that did not (the filter stage is one command per view).
//!
//! `<output>/.cellscan/<stage>.progress.json` is written, atomically, after each command of a
//! stage with more than one; it counts only under the same stage fingerprint, and a completed
//! command is skipped only while every file it names in the output folder is still there.

use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The completed commands of one stage run.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct StageProgress {
    /// The stage fingerprint they were run under.
    pub fingerprint: String,
    /// Indices of the completed commands.
    pub done: Vec<usize>,
}

/// `<output>/.cellscan/<stage>.progress.json`.
pub fn progress_path(output: &Path, stage: &str) -> PathBuf {
    output
        .join(".cellscan")
        .join(format!("{stage}.progress.json"))
}

impl StageProgress {
    /// The progress left in `path` under `fingerprint`; empty when there is none, it does not
    /// parse, or it was made under another fingerprint.
    pub fn load(path: &Path, fingerprint: &str) -> Self {
        let found = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<Self>(&t).ok())
            .filter(|p| p.fingerprint == fingerprint);
        found.unwrap_or_else(|| Self {
            fingerprint: fingerprint.to_string(),
            done: Vec::new(),
        })
    }

    /// Whether command `i` (`cmd`) completed and its files in `output` are all still there.
    pub fn can_skip(&self, i: usize, cmd: &[String], output: &Path) -> bool {
        self.done.contains(&i) && files_in(cmd, output).iter().all(|p| p.is_file())
    }

    /// Records command `i` as completed, in `path`.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn mark(&mut self, i: usize, path: &Path) -> Result<()> {
        if !self.done.contains(&i) {
            self.done.push(i);
            self.done.sort_unstable();
        }
        let text = serde_json::to_string(self)?;
        cellscan_io::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
        Ok(())
    }
}

/// The arguments of `cmd` that name a path inside `output`: the files it reads from earlier
/// commands and the files it writes.
fn files_in(cmd: &[String], output: &Path) -> Vec<PathBuf> {
    cmd.iter()
        .map(PathBuf::from)
        .filter(|p| p.starts_with(output) && p != output)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_counts_under_its_fingerprint_while_the_files_are_there() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir_all(out.join(".cellscan")).unwrap();
        std::fs::create_dir_all(out.join("filter")).unwrap();
        let path = progress_path(&out, "filter");
        let s = |p: PathBuf| p.to_string_lossy().into_owned();
        let cmd = vec![
            "filter".to_string(),
            "/elsewhere/v0.ply".into(),
            "-o".into(),
            s(out.join("filter/v0.ply")),
        ];
        let mut p = StageProgress::load(&path, "abc");
        assert!(!p.can_skip(0, &cmd, &out));
        p.mark(0, &path).unwrap();
        let again = StageProgress::load(&path, "abc");
        assert_eq!(again.done, [0]);
        assert!(!again.can_skip(0, &cmd, &out), "its output is missing");
        std::fs::write(out.join("filter/v0.ply"), "ply").unwrap();
        assert!(again.can_skip(0, &cmd, &out));
        assert!(!again.can_skip(1, &cmd, &out));
        assert!(StageProgress::load(&path, "other").done.is_empty());
        std::fs::write(&path, "{\"fingerprint\": \"abc\", \"done\": [").unwrap();
        assert!(StageProgress::load(&path, "abc").done.is_empty());
    }
}
