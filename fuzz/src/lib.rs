//! What the cellscan fuzz targets share: the checks every reader's result must pass, and the E57
//! page fix-up that lets mutations reach past the page checksums.

use cellscan_io::{Loaded, ReadOptions};
use std::path::Path;

/// Reads `data` as a file named `name` (its extension picks the reader) and checks the result.
///
/// An error is a good answer; a panic, a hang or a runaway allocation is the bug libFuzzer finds.
/// A result that is read must be self-consistent: every triangle refers to a vertex, every
/// attribute has one entry per point, an organized grid covers exactly the points.
pub fn read_and_check(name: &str, data: &[u8]) {
    for opts in [
        ReadOptions::default(),
        ReadOptions {
            keep_invalid: true,
            ..ReadOptions::default()
        },
    ] {
        if let Ok(loaded) = cellscan_io::read_bytes(Path::new(name), data, &opts) {
            check(&loaded);
        }
    }
}

fn check(loaded: &Loaded) {
    let n = loaded.cloud.positions.len();
    if let Err(e) = loaded.cloud.validate() {
        panic!("the reader returned an inconsistent cloud: {e}");
    }
    if loaded.is_mesh() {
        let mesh = loaded.clone().into_mesh();
        if let Err(e) = mesh.validate() {
            panic!("the reader returned an inconsistent mesh: {e}");
        }
    }
    if let Some((w, h)) = loaded.grid {
        assert_eq!(
            w as usize * h as usize,
            n,
            "grid {w}x{h} does not cover the {n} points"
        );
    }
}

/// CRC-32C (Castagnoli), as E57 pages carry it.
fn crc32c(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0x82F6_3B78
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Makes `data` pass the E57 checks that come before the XML: 1024-byte pages (the last one
/// padded with zeros), the header's file length and page size, and every page's checksum.
/// Returns `None` for data too short to hold the 48-byte header.
pub fn e57_fix_pages(data: &[u8]) -> Option<Vec<u8>> {
    const PAGE: usize = 1024;
    const LOGICAL: usize = PAGE - 4;
    if data.len() < 48 {
        return None;
    }
    let mut out = data.to_vec();
    let pages = out.len().div_ceil(PAGE);
    out.resize(pages * PAGE, 0);
    let len = out.len() as u64;
    out[16..24].copy_from_slice(&len.to_le_bytes());
    out[40..48].copy_from_slice(&(PAGE as u64).to_le_bytes());
    for page in out.chunks_exact_mut(PAGE) {
        let crc = crc32c(&page[..LOGICAL]);
        page[LOGICAL..].copy_from_slice(&crc.to_be_bytes());
    }
    Some(out)
}

/// `data` as text, as the path readers take it (`read_to_string` refuses other bytes).
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Writes `data` to a per-process scratch file (in /dev/shm when it exists) for readers that take a
/// path, and returns its path; `None` when it cannot be written.
pub fn scratch_file(name: &str, data: &[u8]) -> Option<std::path::PathBuf> {
    let shm = Path::new("/dev/shm");
    let dir = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let path = dir.join(format!("cellscan-fuzz-{}-{name}", std::process::id()));
    std::fs::write(&path, data).ok()?;
    Some(path)
}
