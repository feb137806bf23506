//! Files in and out: PLY, PCD, XYZ/CSV/TXT, STL, OBJ, E57, and depth images to clouds.
//!
//! No algorithms live here. Every reader takes the whole file as bytes, checks each count
//! in a header against the bytes that are really there before it allocates, and reports bad
//! input as an [`Error`] naming the file and the place (line or byte offset). Big binary PLY scans
//! can be read a chunk at a time instead ([`read_cloud_chunks`]). Every writer
//! writes to a temporary file beside the target and renames it, so an output is whole or absent.

mod atomic;
mod chunks;
mod error;
mod format;
mod loaded;
mod options;
mod read;
mod source;
mod text_file;
mod write;

mod e57;
mod obj;
mod pcd;
mod ply;
mod stl;
mod xyz;

mod depth;
mod intrinsics;
mod pose_io;

pub use atomic::{is_temporary, remove_temporaries, write_atomic};
pub use chunks::{CloudChunks, DEFAULT_CHUNK_POINTS, read_cloud_chunks};
pub use depth::{
    ColorImage, DepthError, DepthImage, DepthToCloudParams, depth_to_cloud, read_color_image,
    read_depth_image,
};
pub use error::{Error, Place};
pub use format::Format;
pub use intrinsics::{CameraFile, Distortion, PinholeIntrinsics, read_camera, read_intrinsics};
pub use loaded::Loaded;
pub use options::{Encoding, ReadOptions, WriteOptions};
pub use pose_io::{read_pose, read_pose_file, read_trajectory_log, write_pose};
pub use read::{read, read_bytes, read_cloud, read_from, read_mesh};
pub use source::MAX_LINE_BYTES;
pub use text_file::{MAX_TEXT_FILE_BYTES, read_text_file};
pub use write::{write_cloud, write_mesh};
