//! Integration tests of the `cellscan` binary (one test binary, as ripgrep and parry do).

mod bad_input;
mod bag;
mod bigscan;
mod calibrate;
mod convert;
mod demo;
mod depth2cloud;
mod determinism;
mod filter;
mod handeye;
mod hostile_text;
mod info;
mod interrupt;
mod paint;
mod reconstruct;
mod register;
mod report;
mod run;
mod simulate;
mod util;
