//! Integration tests of cellscan-calib (one binary).

mod bad_input;
mod cad_accuracy;
mod cad_bad_input;
mod cad_data;
mod cad_options;
mod cad_sim;
mod camodocal;
mod camodocal_conditioning;
mod files;
mod hostile;
mod refine;
mod scans;
mod solvers;
mod synth;
mod uncertainty;
