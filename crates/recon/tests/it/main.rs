//! Integration tests of cellscan-recon (one binary).

mod accuracy;
mod hostile;
mod isolated;
mod peer_chain;
mod pose_graph;
mod reconstruct;
mod rng;
mod view_set;
