//! Reading a big scan a chunk at a time with a progress bar (stderr, drawn only on a terminal), for
//! the verbs that must not hold a 50M-point file twice (`filter --voxel`, `calibrate`).

use anyhow::Result;
use cellscan_cloud::PointCloud;
use cellscan_io::{DEFAULT_CHUNK_POINTS, ReadOptions, read_cloud_chunks};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;

/// What a chunked read went through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkedRead {
    /// Points given to the callback (invalid ones dropped).
    pub points: u64,
    /// Points dropped for a NaN or infinite coordinate.
    pub invalid: usize,
    /// Whether the file was read chunk by chunk (binary PLY) rather than whole.
    pub streamed: bool,
}

/// Reads `path` chunk by chunk, giving each chunk (in metres, invalid points handled by `opts`) to
/// `each` with the points the file declares (for reserving), with a bar labelled `label` unless
/// `quiet` or stderr is not a terminal.
pub fn for_each_chunk(
    path: &Path,
    opts: &ReadOptions,
    quiet: bool,
    label: &str,
    mut each: impl FnMut(PointCloud, u64) -> Result<()>,
) -> Result<ChunkedRead> {
    let mut chunks = read_cloud_chunks(path, opts, DEFAULT_CHUNK_POINTS)?;
    let target = if !quiet && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let (len, _) = chunks.bytes();
    let total = chunks.total_points();
    let bar = ProgressBar::with_draw_target(Some(len), target);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>12} [{bar:30}] {bytes}/{total_bytes} {elapsed} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(label.to_string());
    let mut points = 0u64;
    let result = (|| {
        while let Some(chunk) = chunks.next() {
            let chunk = chunk?;
            points += chunk.len() as u64;
            each(chunk, total)?;
            bar.set_position(chunks.bytes().1);
        }
        Ok::<_, anyhow::Error>(())
    })();
    bar.finish_and_clear();
    result?;
    Ok(ChunkedRead {
        points,
        invalid: chunks.invalid_points(),
        streamed: chunks.is_streamed(),
    })
}
