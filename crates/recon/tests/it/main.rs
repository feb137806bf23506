//! Integration tests of cellscan-recon (one binary).

mod accuracy;
mod hostile;
mod isolated;
mod pose_graph;
mod reconstruct;
mod rng;
mod view_set;
