//! `cellscan run`: a job file's stages run in order, each one's verb as a child process, skipped
//! when its inputs and settings have not changed, resumed after an interruption.

mod child;
mod derived_views;
mod file;
mod fingerprint;
mod plan;
mod progress;
mod report_data;
mod runner;
mod stage;

pub use child::exit_with_runner;
pub use file::Job;
pub use plan::stage_dir;
pub use report_data::TRUTH_CHECK;
pub use runner::{RunOptions, run_job};
pub use stage::StageFailed;
