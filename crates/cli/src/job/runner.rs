//! Running a job: each stage planned, skipped when its fingerprint and outputs say it is done, else
//! its verbs run as child processes of this same binary, their output appended to the job's log.
//!
//! A stage counts as done only once its record is written, after every output is in place, and
//! each verb writes its files whole or not at all: a run killed at any moment leaves the earlier
//! stages done and the interrupted one to be resumed by the next `cellscan run`, which re-runs
//! only the commands of it that had not completed. The verbs die with the runner
//! ([`super::child`]); one run at a time holds the output folder (`.cellscan/lock`), and it
//! sweeps the temporary files a killed writer left before it starts.

use super::child::{open_lock_file, run_tied, wait_for_orphans};
use super::file::Job;
use super::plan::{STAGES, plan};
use super::progress::{StageProgress, progress_path};
use super::report_data;
use super::stage::{Stage, StageFailed, StageRecord};
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How a run talks.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Run every stage even when it is up to date.
    pub force: bool,
    /// Print nothing but errors.
    pub quiet: bool,
    /// Also print each verb's own output.
    pub verbose: bool,
    /// After a failing stage, still run the later stages that do not need its outputs (as
    /// `make -k`); the run fails at the end.
    pub keep_going: bool,
}

/// What happened to one stage.
#[derive(Debug, Clone)]
pub struct StageOutcome {
    /// The stage.
    pub name: &'static str,
    /// It ran (`false`: it was up to date).
    pub ran: bool,
    /// Seconds it took (from its record when skipped).
    pub seconds: f64,
    /// Its outputs.
    pub outputs: Vec<PathBuf>,
}

/// Appends to `<output>/cellscan.log`.
struct Log(std::fs::File);

impl Log {
    fn open(output: &Path) -> Result<Self> {
        let path = output.join("cellscan.log");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self(file))
    }

    fn line(&mut self, text: &str) {
        // The log is a convenience: a full disk must not fail the job that it describes.
        let _ = writeln!(self.0, "{text}");
    }
}

fn quoted(cmd: &[String]) -> String {
    let words: Vec<String> = cmd
        .iter()
        .map(|w| {
            if w.is_empty() || w.contains(|c: char| c.is_whitespace() || "'\"$\\".contains(c)) {
                format!("'{}'", w.replace('\'', r"'\''"))
            } else {
                w.clone()
            }
        })
        .collect();
    format!("cellscan {}", words.join(" "))
}

/// Runs every stage of `job` in order.
///
/// # Errors
/// The first stage that fails, as [`StageFailed`] (its exit code kept); the output folder keeps
/// whatever the earlier stages wrote.
pub fn run_job(job: &Job, opts: RunOptions) -> Result<Vec<StageOutcome>> {
    std::fs::create_dir_all(job.output.join(".cellscan"))
        .with_context(|| format!("creating {}", job.output.display()))?;
    let _lock = lock_output(&job.output)?;
    let mut log = Log::open(&job.output)?;
    log.line(&format!("== cellscan run {}", job.file.display()));
    if !wait_for_orphans(&job.output)? {
        log.line("-- a stage of an earlier run is still writing; its temporary files are kept");
    }
    // Leftovers of writers killed mid-write: hidden, never taken for outputs, but not kept either.
    match cellscan_io::remove_temporaries(&job.output) {
        Ok(0) => {}
        Ok(n) => log.line(&format!(
            "-- removed {n} temporary files of an interrupted run"
        )),
        Err(e) => log.line(&format!("-- could not sweep the temporary files: {e}")),
    }
    let exe = std::env::current_exe().context("locating the cellscan binary")?;
    let mut outcomes = Vec::new();
    let mut first_failure: Option<anyhow::Error> = None;
    for name in STAGES {
        let stage = if name == "report" {
            if !job.report {
                continue;
            }
            report_data::plan_report(job, &outcomes)?
        } else {
            match plan(job, name)? {
                Some(s) => s,
                None => continue,
            }
        };
        if first_failure.is_some() && stage.inputs.iter().any(|p| !p.is_file()) {
            continue;
        }
        let outcome = match run_stage(&exe, job, &stage, opts, &mut log) {
            Ok(o) => o,
            Err(e) if opts.keep_going => {
                if !opts.quiet {
                    eprintln!(
                        "{:<12} FAILED     (going on with the stages that do not need it)",
                        stage.name
                    );
                }
                log.line(&format!("-- {}: failed: {e:#}", stage.name));
                first_failure.get_or_insert(e);
                continue;
            }
            Err(e) => return Err(e),
        };
        if !opts.quiet {
            let what = if outcome.ran { "ran" } else { "up to date" };
            let first = outcome
                .outputs
                .first()
                .map(|p| p.display().to_string())
                .unwrap_or_default();
            eprintln!(
                "{:<12} {what:<10} {:>7.1} s  {first}",
                outcome.name, outcome.seconds
            );
        }
        outcomes.push(outcome);
    }
    match first_failure {
        Some(e) => Err(e),
        None => Ok(outcomes),
    }
}

/// Holds `<output>/.cellscan/lock` for the run (released when the process ends, however it ends).
fn lock_output(output: &Path) -> Result<std::fs::File> {
    let path = output.join(".cellscan").join("lock");
    let file = open_lock_file(&path)?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(crate::exit::BadInput(format!(
            "{}: another `cellscan run` is using this output folder",
            output.display()
        ))
        .into()),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(anyhow::Error::new(e).context(format!("locking {}", path.display())))
        }
    }
}

fn run_stage(
    exe: &Path,
    job: &Job,
    stage: &Stage,
    opts: RunOptions,
    log: &mut Log,
) -> Result<StageOutcome> {
    let fingerprint = stage
        .fingerprint()
        .with_context(|| format!("stage `{}`: reading its inputs", stage.name))?;
    let record_path = stage.record_path(&job.output);
    if !opts.force && stage.is_up_to_date(&job.output, &fingerprint) {
        let seconds = std::fs::read_to_string(&record_path)
            .ok()
            .and_then(|t| serde_json::from_str::<StageRecord>(&t).ok())
            .map_or(0.0, |r| r.seconds);
        log.line(&format!("-- {}: up to date ({fingerprint})", stage.name));
        return Ok(StageOutcome {
            name: stage.name,
            ran: false,
            seconds,
            outputs: stage.outputs.clone(),
        });
    }
    // A stale record must not survive a stage that is now half re-run.
    let _ = std::fs::remove_file(&record_path);
    for out in &stage.outputs {
        if let Some(dir) = out.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
    }
    let start = Instant::now();
    let progress_file = progress_path(&job.output, stage.name);
    let mut progress = StageProgress::load(&progress_file, &fingerprint);
    if opts.force {
        progress.done.clear();
    }
    for (i, cmd) in stage.commands.iter().enumerate() {
        if progress.can_skip(i, cmd, &job.output) {
            log.line(&format!("-- {}: done before: {}", stage.name, quoted(cmd)));
            continue;
        }
        log.line(&format!("-- {}: {}", stage.name, quoted(cmd)));
        let out =
            run_tied(exe, cmd, &job.output).with_context(|| format!("stage `{}`", stage.name))?;
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        log.line(stdout.trim_end());
        log.line(stderr.trim_end());
        if opts.verbose {
            eprint!("{stdout}{stderr}");
        }
        if !out.status.success() {
            let tail: Vec<&str> = stderr.lines().rev().take(12).collect();
            let message = tail.into_iter().rev().collect::<Vec<_>>().join("\n");
            return Err(StageFailed {
                stage: stage.name,
                code: out.status.code().unwrap_or(1),
                message: format!("  {}\n{message}", quoted(cmd)),
            }
            .into());
        }
        if stage.commands.len() > 1 {
            progress.mark(i, &progress_file)?;
        }
    }
    if let Some(missing) = stage.outputs.iter().find(|p| !p.is_file()) {
        anyhow::bail!(
            "stage `{}` finished without writing {}",
            stage.name,
            missing.display()
        );
    }
    let seconds = start.elapsed().as_secs_f64();
    let record = StageRecord {
        fingerprint,
        commands: stage.commands.clone(),
        outputs: stage.outputs.clone(),
        seconds,
    };
    let text = serde_json::to_string_pretty(&record)?;
    cellscan_io::write_atomic(&record_path, |w| w.write_all(text.as_bytes()))?;
    let _ = std::fs::remove_file(&progress_file);
    Ok(StageOutcome {
        name: stage.name,
        ran: true,
        seconds,
        outputs: stage.outputs.clone(),
    })
}
