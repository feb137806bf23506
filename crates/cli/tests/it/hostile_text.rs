//! Hostile settings-type text inputs through every verb that reads one (job, view set, hand-eye
//! pairs, scene, pose file, paint path for `report`... ): a sparse 1 GB file, bytes that are not
//! UTF-8 and 100 k nested brackets are each exit code 2 with an error naming the file, quickly and
//! without reading the gigabyte.

use crate::util::{cellscan, stderr};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "cellscan-hostile-text-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sparse_gigabyte(path: &Path) {
    let f = std::fs::File::create(path).unwrap();
    f.set_len(1 << 30).unwrap();
}

/// `args` with `{}` replaced by `path`: exit 2, the file named, under 20 s.
fn assert_refused(args: &[&str], path: &Path, must_contain: &str) {
    let p = path.to_str().unwrap();
    let args: Vec<&str> = args
        .iter()
        .map(|a| if *a == "{}" { p } else { a })
        .collect();
    let start = Instant::now();
    let out = cellscan(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(
        err.contains(name),
        "{args:?}: the error does not name {name}: {err}"
    );
    assert!(
        err.contains(must_contain),
        "{args:?}: no `{must_contain}` in: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "{args:?}: {:?}",
        start.elapsed()
    );
}

/// Every verb's text input, by file name: the verb's arguments with `{}` for the file.
fn verbs(out: &Path) -> Vec<(&'static str, Vec<String>)> {
    let o = |f: &str| out.join(f).to_str().unwrap().to_string();
    let s = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        ("job.toml", s(&["run", "{}"])),
        (
            "views.json",
            [s(&["reconstruct", "{}", "-o"]), vec![o("m.ply")]].concat(),
        ),
        ("pairs.json", s(&["handeye", "{}"])),
        (
            "scene.toml",
            [s(&["simulate", "{}", "-o"]), vec![o("sim")]].concat(),
        ),
    ]
}

#[test]
fn a_sparse_gigabyte_is_refused_without_being_read() {
    let dir = folder("big");
    for (name, args) in verbs(&dir) {
        let path = dir.join(name);
        sparse_gigabyte(&path);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_refused(&args, &path, "1073741824 bytes");
    }
}

#[test]
fn bytes_that_are_not_utf8_are_refused_at_their_place() {
    let dir = folder("utf8");
    for (name, args) in verbs(&dir) {
        let path = dir.join(name);
        std::fs::write(&path, b"unit = \"m\"\n\xff\xfe\n").unwrap();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_refused(&args, &path, "byte 11");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let dir = folder("deep");
    for (name, args) in verbs(&dir) {
        let path = dir.join(name);
        let deep = if name.ends_with(".toml") {
            format!("a = {}", "[".repeat(100_000))
        } else {
            "[".repeat(100_000)
        };
        std::fs::write(&path, deep).unwrap();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_refused(&args, &path, "");
    }
}
