//! `cellscan run` killed at seeded moments, by SIGINT and by SIGKILL: every output is whole (the
//! bytes of an uninterrupted run) or absent, no verb runs on after its runner, and the next run
//! resumes, re-running only what had not finished, into the bytes of the uninterrupted run.
//!
//! Files that legitimately differ between runs, and so are left out of the comparison:
//! `cellscan.log` (the log, with times) and `.cellscan/` (the runner's bookkeeping: each finished
//! stage's record with its wall time, the progress of an unfinished one, the lock). Every output
//! of every stage is compared byte for byte.

use crate::determinism::{fixture, job_copy};
use crate::util::{cellscan, stderr};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small cell: the door panel on a table, a target for the hand-eye stations, an exact robot.
const SCENE: &str = r#"
name = "small"
[[objects]]
name = "door"
role = "part"
shape = { kind = "panel", cell_m = 0.008 }
position_m = [0.40, 0.0, 0.09]
rpy_deg = [0.0, 0.0, 90.0]
[[objects]]
name = "table_top"
shape = { kind = "box", size_m = [0.8, 1.0, 0.04] }
position_m = [0.15, -0.5, -0.04]
[arm]
mount = "eye_in_hand"
base = { position_m = [0.0, -0.2, 0.0] }
camera = { position_m = [0.0, -0.06, 0.05], rpy_deg = [0.0, 0.0, 90.0] }
error = { rotation_deg = 0.3, translation_mm = 2.0 }
[camera]
width = 128
height = 80
[views]
kind = "hemisphere"
count = 4
radius_m = 0.35
min_elevation_deg = 55.0
max_elevation_deg = 80.0
[scanner]
azimuth_step_deg = 2.0
elevation_step_deg = 2.0
[[stations]]
position_m = [1.5, -1.2, 0.8]
[target]
position_m = [0.3, 0.3, 0.0]
"#;

/// The small job on `sim/`: hand-eye, filter, reconstruct, paint (with a DOBOT program), report.
const JOB: &str = r#"output = "out"

[handeye]
stations = "sim/handeye.json"
mount = "eye-in-hand"

[filter]
steps = ["--crop-range", "0.1m,0.7m", "--voxel", "3mm", "--remove-plane", "3mm", "--largest-cluster", "8mm"]

[reconstruct]
views = "sim/viewset.json"

[paint]
spray_width = "80mm"
overlap = "auto"
standoff = "150mm"
speed = "300mm/s"
target_thickness = 50
robot = "dobot"

[report]
enabled = true
"#;

/// Simulates the small cell into `dir/sim` and writes `dir/job.toml`; returns the job file.
pub fn small_job(dir: &Path) -> PathBuf {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let sim = dir.join("sim");
    let out = cellscan(&[
        "simulate",
        scene.to_str().unwrap(),
        "-o",
        sim.to_str().unwrap(),
        "--seed",
        "3",
    ]);
    assert!(out.status.success(), "simulate: {}", stderr(&out));
    let job = dir.join("job.toml");
    std::fs::write(&job, JOB).unwrap();
    job
}

/// Whether a path (relative to the output folder) is the runner's log or bookkeeping.
fn is_bookkeeping(rel: &Path) -> bool {
    rel == Path::new("cellscan.log") || rel.starts_with(".cellscan")
}

/// Every file under `dir`, by its path relative to `dir`, with its bytes.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let path = e.unwrap().path();
            if path.is_dir() {
                todo.push(path);
            } else if let Ok(bytes) = std::fs::read(&path) {
                files.insert(path.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    files
}

/// The outputs of a snapshot: no log, no bookkeeping.
pub fn outputs(files: &BTreeMap<PathBuf, Vec<u8>>) -> BTreeMap<PathBuf, Vec<u8>> {
    files
        .iter()
        .filter(|(p, _)| !is_bookkeeping(p))
        .map(|(p, b)| (p.clone(), b.clone()))
        .collect()
}

fn is_temporary(rel: &Path) -> bool {
    rel.file_name().is_some_and(cellscan_io::is_temporary)
}

/// Processes (other than zombies) whose command line names `needle`.
fn processes_naming(needle: &str) -> Vec<String> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return found;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        if !name.to_string_lossy().bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(needle) {
                found.push(format!("{}: {cmd}", name.to_string_lossy()));
            }
        }
    }
    found
}

/// splitmix64: a seeded stream of uniform numbers in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[derive(Debug, Clone, Copy)]
enum Signal {
    Int,
    Kill,
}

/// The stages whose record and outputs say they are done (their names, from `.cellscan/`).
fn done_stages(out: &Path) -> Vec<String> {
    let mut done = Vec::new();
    let Ok(entries) = std::fs::read_dir(out.join(".cellscan")) else {
        return done;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stage) = name.strip_suffix(".json") else {
            continue;
        };
        if stage.ends_with(".progress") {
            continue;
        }
        let record: serde_json::Value =
            serde_json::from_slice(&std::fs::read(e.path()).unwrap()).expect("records are whole");
        let all = record["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| Path::new(p.as_str().unwrap()).is_file());
        if all {
            done.push(stage.to_string());
        }
    }
    done.sort();
    done
}

/// How many filter commands the progress file says completed.
fn filter_commands_done(out: &Path) -> usize {
    std::fs::read(out.join(".cellscan/filter.progress.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|v| v["done"].as_array().map(Vec::len))
        .unwrap_or(0)
}

/// The part of the log written by the last run.
fn last_log_segment(out: &Path) -> String {
    let log = std::fs::read_to_string(out.join("cellscan.log")).unwrap_or_default();
    match log.rfind("== cellscan run ") {
        Some(i) => log[i..].to_string(),
        None => String::new(),
    }
}

/// Checks a run's resumption: the stages `done` before it say "up to date" when they appear on
/// its stderr, and its first `filter_done` filter commands were taken as done, the next one run.
fn check_resumed(text: &str, log: &str, done: &[String], filter_done: usize) {
    for stage in done {
        if let Some(line) = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(stage))
        {
            assert!(
                line.contains("up to date"),
                "{stage} was done, yet: {line}\n{text}"
            );
        }
    }
    let filter: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("-- filter: "))
        .collect();
    for (i, line) in filter.iter().enumerate() {
        let skipped = line.starts_with("-- filter: done before: ");
        assert_eq!(
            skipped,
            i < filter_done,
            "filter command {i} with {filter_done} done before: {line}"
        );
    }
}

/// Checks the folder right after a kill: every file an output of the reference (same bytes), a
/// temporary file of a killed writer, or bookkeeping; no verb still running.
fn check_after_kill(out: &Path, reference: &BTreeMap<PathBuf, Vec<u8>>, what: &str) -> usize {
    let needle = out.to_string_lossy().into_owned();
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        let alive = processes_naming(&needle);
        if alive.is_empty() {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "{what}: verbs still running after their runner died:\n{}",
            alive.join("\n")
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut temporaries = 0;
    for (rel, bytes) in snapshot(out) {
        if is_bookkeeping(&rel) {
            if rel.extension().is_some_and(|e| e == "json") {
                assert!(
                    serde_json::from_slice::<serde_json::Value>(&bytes).is_ok(),
                    "{what}: {} is not whole",
                    rel.display()
                );
            }
            continue;
        }
        if is_temporary(&rel) {
            temporaries += 1;
            continue;
        }
        let Some(whole) = reference.get(&rel) else {
            panic!("{what}: {} is no output of the job", rel.display());
        };
        assert!(
            *whole == bytes,
            "{what}: {} differs from the uninterrupted run's ({} vs {} bytes)",
            rel.display(),
            bytes.len(),
            whole.len()
        );
    }
    temporaries
}

#[test]
fn killed_runs_leave_whole_outputs_and_resume_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let job = job_copy("interrupt");
    let out = fixture().join("interrupt_out");
    let _ = std::fs::remove_dir_all(&out);
    let job_arg = job.to_str().unwrap();

    // The uninterrupted run: the bytes every later state is held to.
    let start = Instant::now();
    let first = cellscan(&["run", job_arg]);
    let total = start.elapsed().as_secs_f64();
    assert!(first.status.success(), "{}", stderr(&first));
    let reference = outputs(&snapshot(&out));
    assert!(reference.keys().all(|p| !is_temporary(p)), "{reference:?}");
    for must in [
        "handeye/handeye.json",
        "reconstruct/model.ply",
        "paint/path.json",
        "paint/program.lua",
        "report.html",
    ] {
        assert!(reference.contains_key(Path::new(must)), "{must}");
    }
    let reference_records: BTreeMap<String, serde_json::Value> = snapshot(&out.join(".cellscan"))
        .into_iter()
        .filter_map(|(rel, bytes)| {
            let stage = rel.to_str()?.strip_suffix(".json")?.to_string();
            Some((stage, serde_json::from_slice(&bytes).ok()?))
        })
        .collect();
    let again = cellscan(&["run", job_arg]);
    let text = stderr(&again);
    assert!(again.status.success(), "{text}");
    for stage in ["handeye", "filter", "reconstruct", "paint", "report"] {
        let line = text.lines().find(|l| l.starts_with(stage)).unwrap_or("");
        assert!(line.contains("up to date"), "{stage}: {text}");
    }

    // The stages' times in the uninterrupted run, to spread the kills over what is left to do.
    let seconds: BTreeMap<String, f64> = ["handeye", "filter", "reconstruct", "paint", "report"]
        .iter()
        .map(|stage| {
            let record = reference_records[*stage]["seconds"].as_f64().unwrap();
            (stage.to_string(), record)
        })
        .collect();
    std::fs::remove_dir_all(&out).unwrap();

    // First a kill in the middle of the filter stage (as soon as one view of four is filtered),
    // then kills at seeded moments over the work left, each run resuming the one before: SIGINT
    // and SIGKILL in turn.
    let mut rng = Rng(0x11_2026);
    let mut temporaries = 0;
    let attempts = 7;
    for k in 0..attempts {
        let signal = if k % 2 == 0 {
            Signal::Kill
        } else {
            Signal::Int
        };
        let done = done_stages(&out);
        let filter_done = filter_commands_done(&out);
        let left: f64 = seconds
            .iter()
            .filter(|(stage, _)| !done.contains(stage))
            .map(|(_, s)| s)
            .sum();
        // Stratified: the k-th kill falls in the ((k * 3) % 6)-th sixth of the work left.
        let delay = (left + 0.1) * (((k * 3) % 6) as f64 + rng.next()) / 6.0;
        let log_file = dir.path().join(format!("run{k}.stderr"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_cellscan"))
            .args(["run", job_arg])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log_file).unwrap())
            .spawn()
            .unwrap();
        let when = if k == 0 {
            let begun = Instant::now();
            while filter_commands_done(&out) == 0 && begun.elapsed() < Duration::from_secs(60) {
                std::thread::sleep(Duration::from_millis(2));
            }
            "once a view was filtered".to_string()
        } else {
            std::thread::sleep(Duration::from_secs_f64(delay));
            format!("after {delay:.2} s")
        };
        match signal {
            Signal::Kill => {
                let _ = child.kill();
            }
            Signal::Int => {
                let _ = Command::new("kill")
                    .args(["-INT", &child.id().to_string()])
                    .status();
            }
        }
        let status = child.wait().unwrap();
        let what = format!("kill {k} ({signal:?} {when}, {status})");
        eprintln!("{what}: done before: {done:?}, filter commands {filter_done}");
        temporaries += check_after_kill(&out, &reference, &what);
        let text = std::fs::read_to_string(&log_file).unwrap();
        check_resumed(&text, &last_log_segment(&out), &done, filter_done);
        if k == 0 {
            let n = filter_commands_done(&out);
            assert!(
                (1..4).contains(&n),
                "{what}: the filter stage was to be cut short, {n} of 4 views done"
            );
        }
    }
    eprintln!(
        "{attempts} kills in a {total:.2} s job; {temporaries} temporary files left by killed writers"
    );

    // The last run finishes the job: the uninterrupted run's bytes, no temporary file left (not
    // even one planted as a writer killed mid-write would leave it, with a pid no process has).
    std::fs::create_dir_all(out.join("paint")).unwrap();
    let planted = out.join("paint/.path.json.tmp-3999999999-0");
    std::fs::write(&planted, "{\"passes\": [[").unwrap();
    let done = done_stages(&out);
    let filter_done = filter_commands_done(&out);
    let last = cellscan(&["run", job_arg]);
    let text = stderr(&last);
    assert!(last.status.success(), "{text}");
    check_resumed(&text, &last_log_segment(&out), &done, filter_done);
    assert!(!planted.exists(), "the stale temporary was swept");
    let resumed = outputs(&snapshot(&out));
    let names = |m: &BTreeMap<PathBuf, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&resumed), names(&reference));
    for (rel, bytes) in &reference {
        assert!(
            resumed[rel] == *bytes,
            "{} differs after resuming",
            rel.display()
        );
    }
}

#[test]
fn a_second_run_on_the_same_folder_is_refused() {
    let job = job_copy("locked");
    let out = fixture().join("locked_out");
    let _ = std::fs::remove_dir_all(&out);
    let mut first = Command::new(env!("CARGO_BIN_EXE_cellscan"))
        .args(["run", job.to_str().unwrap(), "--quiet"])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    // Once the first run is inside the job (its first stage done), a second one is turned away.
    let begun = Instant::now();
    while !out.join(".cellscan/handeye.json").is_file() && begun.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(2));
    }
    let second = cellscan(&["run", job.to_str().unwrap()]);
    let still_running = first.try_wait().unwrap().is_none();
    let text = stderr(&second);
    if still_running {
        assert_eq!(second.status.code(), Some(2), "{text}");
        assert!(text.contains("another `cellscan run`"), "{text}");
    } else {
        eprintln!("the first run ended before the second started: the lock was not tried");
    }
    assert!(first.wait().unwrap().success());
    let third = cellscan(&["run", job.to_str().unwrap()]);
    assert!(
        third.status.success(),
        "the lock goes with its run: {}",
        stderr(&third)
    );
}

/// A stage of a killed run takes a moment to notice that its runner is gone: a run started at
/// once waits for it before sweeping, so the temporary file it was writing goes too.
#[test]
fn an_orphaned_stage_is_waited_for_before_the_sweep() {
    let job = job_copy("orphan");
    let out = fixture().join("orphan_out");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(out.join(".cellscan")).unwrap();
    std::fs::create_dir_all(out.join("paint")).unwrap();
    // The orphan, played by this process: it holds the stage lock and its temporary file, and
    // exits (lets both go, the file left behind) a little after the new run has started.
    let stage_lock = std::fs::File::create(out.join(".cellscan/stage.lock")).unwrap();
    stage_lock.lock().unwrap();
    let temporary = out.join(format!("paint/.path.json.tmp-{}-0", std::process::id()));
    let writing = std::fs::File::create(&temporary).unwrap();
    writing.lock().unwrap();
    let orphan = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(400));
        drop(writing);
        drop(stage_lock);
    });
    let run = cellscan(&["run", job.to_str().unwrap()]);
    orphan.join().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(!temporary.exists(), "the orphan's temporary file was swept");
    let log = std::fs::read_to_string(out.join("cellscan.log")).unwrap();
    assert!(log.contains("removed 1 temporary files"), "{log}");
}
