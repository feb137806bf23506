//! A stage's verb as a child process that dies with its runner.
//!
//! The runner gives each child a pipe as its stdin and keeps the writing end open until the child
//! is done. When the runner dies (SIGINT, SIGKILL, a crash), the kernel closes that end, the
//! child's watcher thread reads end-of-file and the child exits at once: no orphaned verb goes on
//! writing into a job folder that the next `cellscan run` is resuming. Without `libc`: no signal
//! handler and no `prctl`, only a pipe, which works whatever killed the runner.

use anyhow::{Context, Result};
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Set in a child's environment by the runner: its stdin is the runner's lifeline.
const LIFELINE: &str = "CELLSCAN_RUNNER_LIFELINE";

/// The exit code of a child whose runner died (as a shell reports a SIGINT).
const ORPHANED: i32 = 130;

/// In a child of `cellscan run`, watches the lifeline and exits when the runner is gone; elsewhere
/// does nothing. Call it first thing in `main`.
pub fn exit_with_runner() {
    if std::env::var_os(LIFELINE).is_none() {
        return;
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

/// Runs `exe args` to the end as a child tied to this process, its output captured.
///
/// # Errors
/// The child cannot be started or waited for.
pub fn run_tied(exe: &Path, args: &[String]) -> Result<Output> {
    let mut child = Command::new(exe)
        .args(args)
        .env(LIFELINE, "1")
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
