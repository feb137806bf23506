//! Whole-or-absent output files: write to a temporary file beside the target, sync it, rename it
//! over the target, sync the folder.
//!
//! A process killed mid-write (SIGKILL, power loss) leaves at most a hidden temporary file,
//! `.<name>.tmp-<pid>-<n>`, never a half-written `<name>`: a reader of `<name>` sees the old file
//! or the new one. [`is_temporary`] recognises those leftovers and [`remove_temporaries`] sweeps
//! them from an output folder (as `cellscan run` does before it resumes a job).

use crate::Error;
use std::ffi::OsStr;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporary files started by this process, so two writes of one path from two threads never share one.
static NEXT: AtomicU64 = AtomicU64::new(0);

/// Writes `path` through `fill`, atomically: the bytes go to a hidden temporary file in the same
/// folder, which is flushed, synced and renamed over `path` only when `fill` succeeded (the folder
/// is then synced too, so the rename survives a power loss). On any error the temporary file is
/// removed and an existing `path` is left untouched.
///
/// # Errors
/// [`Error::Io`] naming `path` when creating, writing or renaming fails.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), Error> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        Error::io(
            path,
            std::io::Error::other("the output path has no file name"),
        )
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        // Held until the process ends or the file is renamed, so a sweep can tell a live writer
        // from a dead one whose process id was reused; a file system without locks goes without.
        let _ = file.lock();
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        w.flush()?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    // The rename is in place for every reader already; syncing the folder only makes it durable,
    // and some file systems cannot open or sync a folder: not worth failing the write for.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Whether `name` is a temporary file of [`write_atomic`] (`.<name>.tmp-<pid>-<n>`), which a
/// killed writer may leave behind.
pub fn is_temporary(name: &OsStr) -> bool {
    let Some(name) = name.to_str() else {
        return false;
    };
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    let Some((stem, tail)) = rest.rsplit_once(".tmp-") else {
        return false;
    };
    let mut parts = tail.split('-');
    let numeric =
        |p: Option<&str>| p.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    !stem.is_empty() && numeric(parts.next()) && numeric(parts.next()) && parts.next().is_none()
}

/// The process id in a temporary file's name.
fn writer_pid(name: &OsStr) -> Option<u32> {
    let tail = name.to_str()?.rsplit_once(".tmp-")?.1;
    tail.split('-').next()?.parse().ok()
}

/// Whether process `pid` is running (on Linux; elsewhere every writer counts as gone).
fn is_running(pid: u32) -> bool {
    cfg!(target_os = "linux") && Path::new("/proc").join(pid.to_string()).exists()
}

/// Whether the temporary file at `path` is still being written: its writer's process is running
/// and still holds the file's lock. A running process id alone is not enough: a killed writer's
/// id is soon reused, by a process or (`/proc/<tid>` exists for them too) a thread. A file that
/// cannot be opened or locked for another reason counts as written, so it is kept. Two limits: a
/// writer between creating its file and locking it (microseconds) looks dead, and where `flock`
/// is emulated by per-process locks (some NFS set-ups) this process's own temporaries look dead
/// to it; `cellscan run` sweeps only holding its output folder's lock, after its stages' orphans
/// have exited.
fn is_being_written(path: &Path, name: &OsStr) -> bool {
    if !writer_pid(name).is_some_and(is_running) {
        return false;
    }
    !matches!(std::fs::File::open(path).map(|f| f.try_lock()), Ok(Ok(())))
}

/// Removes every [`write_atomic`] temporary file under `dir` (its sub-folders too, symbolic links
/// not followed) whose writer is no longer running, and returns how many went. On Linux the
/// temporaries that running writers still hold are left alone; elsewhere call it only when no
/// other process writes under `dir`.
///
/// # Errors
/// [`Error::Io`] when a folder cannot be listed or a temporary file cannot be removed.
pub fn remove_temporaries(dir: &Path) -> Result<usize, Error> {
    let mut removed = 0;
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| Error::io(&d, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&d, e))?;
            let path = entry.path();
            let kind = entry.file_type().map_err(|e| Error::io(&path, e))?;
            if kind.is_dir() {
                todo.push(path);
            } else if kind.is_file()
                && is_temporary(&entry.file_name())
                && !is_being_written(&path, &entry.file_name())
            {
                match std::fs::remove_file(&path) {
                    Ok(()) => removed += 1,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => return Err(Error::io(&path, e)),
                }
            }
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, "old").unwrap();
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_atomic(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
    }

    #[test]
    fn the_temporary_is_recognised_while_it_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cloud.ply");
        let mut seen = Vec::new();
        write_atomic(&path, |w| {
            w.write_all(b"ply")?;
            for e in std::fs::read_dir(dir.path())? {
                seen.push(e?.file_name());
            }
            Ok(())
        })
        .unwrap();
        assert_eq!(seen.len(), 1);
        assert!(is_temporary(&seen[0]), "{seen:?}");
        assert!(!is_temporary(OsStr::new("cloud.ply")));
    }

    #[test]
    fn temporary_names_are_exact() {
        for name in [".a.ply.tmp-12-0", ".x.tmp-1-99"] {
            assert!(is_temporary(OsStr::new(name)), "{name}");
        }
        for name in [
            "a.ply.tmp-12-0",
            ".a.ply.tmp-12",
            ".a.ply.tmp-12-x",
            ".tmp-1-2",
            ".a.tmp-1-2-3",
            ".a.ply",
            ".a.ply.tmp--1",
        ] {
            assert!(!is_temporary(OsStr::new(name)), "{name}");
        }
    }

    #[test]
    fn leftovers_are_swept_and_outputs_kept() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("filter");
        std::fs::create_dir(&sub).unwrap();
        std::fs::write(dir.path().join(".report.json.tmp-3999999999-0"), "half").unwrap();
        std::fs::write(sub.join(".v0.ply.tmp-3999999999-3"), "half").unwrap();
        std::fs::write(sub.join("v0.ply"), "whole").unwrap();
        std::fs::write(sub.join(".hidden"), "mine").unwrap();
        // A temporary of a running writer (this process) that holds it stays, on Linux; one that
        // names a running process but is not held is a dead writer's whose id was reused.
        let live = format!(".v1.ply.tmp-{}-0", std::process::id());
        let held = std::fs::File::create(sub.join(&live)).unwrap();
        held.lock().unwrap();
        let reused = format!(".v2.ply.tmp-{}-0", std::process::id());
        std::fs::write(sub.join(&reused), "half").unwrap();
        assert_eq!(remove_temporaries(dir.path()).unwrap(), 3);
        assert!(!sub.join(&reused).exists());
        drop(held);
        if cfg!(target_os = "linux") {
            std::fs::remove_file(sub.join(&live)).unwrap();
        }
        let mut left: Vec<String> = std::fs::read_dir(&sub)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [".hidden", "v0.ply"]);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
