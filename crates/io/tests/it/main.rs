//! Integration tests of cellscan-io (one binary).

mod depth;
mod e57;
mod hostile;
mod obj;
mod pcd;
mod ply;
mod stl;
mod xyz;
