//! `cellscan run`'s job file (TOML) on arbitrary text. The CLI is a binary crate, so its
//! `job/file.rs` is compiled here as it is (with a stand-in for the CLI's `BadInput`).
#![no_main]

mod exit {
    /// The CLI's bad-input error, as `job/file.rs` uses it.
    #[derive(Debug)]
    pub struct BadInput(pub String);

    impl std::fmt::Display for BadInput {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }

    impl std::error::Error for BadInput {}
}

#[allow(dead_code)]
#[path = "../../crates/cli/src/job/file.rs"]
mod file;

use std::path::Path;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(text) = cellscan_fuzz::text(data) else {
        return;
    };
    let _ = file::Job::parse(text, Path::new("/nonexistent/fuzz/job.toml"));
});
