//! The `cellscan` command line: parse, validate, run one verb.
//!
//! Exit codes: 0 success, 2 bad input (a file, a value or an argument that is wrong), 1 a failure inside.

mod args;
mod commands;
mod config;
mod demo;
mod exit;
mod filter_steps;
mod job;
mod output;
mod scan_read;

use clap::{CommandFactory, FromArgMatches};

fn main() -> std::process::ExitCode {
    job::exit_with_runner();
    let matches = args::Cli::command().get_matches();
    let mut cli = match args::Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    if let (args::Command::Filter(f), Some(("filter", sub))) =
        (&mut cli.command, matches.subcommand())
    {
        f.steps = filter_steps::ordered(sub);
    }
    match commands::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::from(exit::code(&err))
        }
    }
}
