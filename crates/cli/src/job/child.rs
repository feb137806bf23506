//! A stage's verb as a child process that dies with its runner.
//!
//! The runner gives each child a pipe as its stdin and keeps the writing end open until the child
//! is done. When the runner dies (SIGINT, SIGKILL, a crash), the kernel closes that end, the
//! child's watcher thread reads end-of-file and the child exits at once: no orphaned verb goes on
//! writing into a job folder that the next `cellscan run` is resuming. Without `libc`: no signal
//! handler and no `prctl`, only a pipe, which works whatever killed the runner.
//!
//! "At once" still takes the child a moment, and a runner started right after the kill could
//! sweep the folder while the orphan is writing its last temporary file. So each child also holds
//! the job's stage lock (`<output>/.cellscan/stage.lock`, shared) while it lives, and a runner
//! waits for that lock (exclusive: until no child holds it) before it sweeps.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Set in a child's environment by the runner: its stdin is the runner's lifeline.
const LIFELINE: &str = "CELLSCAN_RUNNER_LIFELINE";

/// Set in a child's environment by the runner: the stage lock file the child holds while it lives.
const STAGE_LOCK: &str = "CELLSCAN_STAGE_LOCK";

/// The stage lock of this process, held until it exits.
static HELD_STAGE_LOCK: OnceLock<std::fs::File> = OnceLock::new();

/// How long a runner waits for an orphaned stage of a killed run to exit before it goes on.
const ORPHAN_WAIT: Duration = Duration::from_secs(10);

/// The stage lock file of the job writing into `output`.
fn stage_lock_path(output: &Path) -> PathBuf {
    output.join(".cellscan").join("stage.lock")
}

/// The exit code of a child whose runner died (as a shell reports a SIGINT).
const ORPHANED: i32 = 130;

/// In a child of `cellscan run`, watches the lifeline and exits when the runner is gone; elsewhere
/// does nothing. Call it first thing in `main`.
pub fn exit_with_runner() {
    if std::env::var_os(LIFELINE).is_none() {
        return;
    }
    if let Some(path) = std::env::var_os(STAGE_LOCK) {
        // Best effort: without the lock a runner's sweep only loses the wait for this child.
        if let Ok(file) = std::fs::OpenOptions::new().write(true).open(path)
            && file.try_lock_shared().is_ok()
        {
            let _ = HELD_STAGE_LOCK.set(file);
        }
    }
    let _ = std::thread::Builder::new()
        .name("runner-lifeline".into())
        .spawn(|| {
            // Nothing is ever written: the read returns only at end-of-file (or an error), which
            // means the runner has gone.
            let _ = std::io::copy(&mut std::io::stdin().lock(), &mut std::io::sink());
            std::process::exit(ORPHANED);
        });
}

/// Opens (creating it if needed, never truncating) the lock file at `path`.
///
/// # Errors
/// The file cannot be opened or created.
pub(crate) fn open_lock_file(path: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))
}

/// Waits until no stage of an earlier run writes into `output` any more (an orphan of a killed
/// runner exits within moments), at most [`ORPHAN_WAIT`]; returns whether none does. Call it
/// holding the output folder's run lock, so that no new stage starts meanwhile.
///
/// # Errors
/// The stage lock file cannot be created.
pub fn wait_for_orphans(output: &Path) -> Result<bool> {
    let file = open_lock_file(&stage_lock_path(output))?;
    let begun = Instant::now();
    loop {
        match file.try_lock() {
            Ok(()) => return Ok(true),
            Err(std::fs::TryLockError::WouldBlock) if begun.elapsed() < ORPHAN_WAIT => {
                std::thread::sleep(Duration::from_millis(5));
            }
            // A file system without locks: nothing to wait for.
            Err(std::fs::TryLockError::Error(_)) => return Ok(true),
            Err(std::fs::TryLockError::WouldBlock) => return Ok(false),
        }
    }
}

/// Runs `exe args` to the end as a child tied to this process and to the job writing into
/// `output` (it holds the job's stage lock), its output captured.
///
/// # Errors
/// The child cannot be started or waited for.
pub fn run_tied(exe: &Path, args: &[String], output: &Path) -> Result<Output> {
    let mut child = Command::new(exe)
        .args(args)
        .env(LIFELINE, "1")
        .env(STAGE_LOCK, stage_lock_path(output))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {}", exe.display()))?;
    // `wait_with_output` would close the child's stdin first: hold it until the child is done.
    let lifeline = child.stdin.take();
    let out = child
        .wait_with_output()
        .with_context(|| format!("waiting for {}", exe.display()));
    drop(lifeline);
    out
}
