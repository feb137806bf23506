//! PLY (Stanford polygon file format) 1.0: ascii, binary little and big endian.
//!
//! Our own reader rather than ply-rs, whose generic property path is about 25x slower: the header
//! gives a fixed record layout for binary vertices, decoded in one tight loop; lists (faces) and
//! unknown elements are decoded or skipped element by element.

mod body;
mod chunks;
mod header;
mod read;
mod vertex;
mod write;

pub(crate) use chunks::PlyChunks;
pub(crate) use read::read;
pub(crate) use write::write;
