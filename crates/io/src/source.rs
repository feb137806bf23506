//! Gathering a file's bytes from a reader in bounded memory: the line-length cap of the text parts
//! and the check that the file did not change length while it was read.

use crate::{Error, Format, Place};
use std::io::Read;
use std::path::Path;

/// The longest line accepted in a text file or a text header (1 MiB). Real lines are far shorter;
/// a longer one is a broken or hostile file, refused before it is held in memory.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Bytes read at a time, and the most reserved up front from a stated length.
const CHUNK: usize = 1 << 16;
const MAX_RESERVE: u64 = 64 << 20;

/// Watches the text part of a file as its bytes arrive: every line shorter than [`MAX_LINE_BYTES`].
pub(crate) struct LineGuard {
    format: Format,
    /// Still in the text part (the whole file for XYZ and OBJ, the header for PLY and PCD).
    active: bool,
    line: usize,
    line_len: usize,
    /// The current line's first bytes, to tell a PLY/PCD header's last line.
    start: Vec<u8>,
    offset: u64,
}

impl LineGuard {
    /// A guard for a file of `format`; `binary_stl` says an STL file is binary (no lines).
    pub(crate) fn new(format: Format, binary_stl: bool) -> Self {
        Self {
            format,
            active: format != Format::E57 && !(format == Format::Stl && binary_stl),
            line: 1,
            line_len: 0,
            start: Vec::new(),
            offset: 0,
        }
    }

    /// Checks the next bytes of the file.
    pub(crate) fn feed(&mut self, path: &Path, bytes: &[u8]) -> Result<(), Error> {
        let mut i = 0;
        while self.active && i < bytes.len() {
            let rest = &bytes[i..];
            let stl = self.format == Format::Stl;
            let end = rest.iter().position(|&b| b == b'\n' || (stl && b == 0));
            let piece = &rest[..end.unwrap_or(rest.len())];
            if self.start.len() < 16 {
                let take = piece.len().min(16 - self.start.len());
                self.start.extend_from_slice(&piece[..take]);
            }
            self.line_len += piece.len();
            if self.line_len > MAX_LINE_BYTES {
                return Err(Error::parse(
                    path,
                    Place::Line(self.line),
                    format!(
                        "line is longer than {} MiB (from byte {}): not a {} file, or a broken one",
                        MAX_LINE_BYTES >> 20,
                        self.offset + (i + piece.len()) as u64 - self.line_len as u64,
                        self.format.name()
                    ),
                ));
            }
            match end {
                None => i = bytes.len(),
                Some(e) if rest[e] == 0 => {
                    // A NUL byte: binary data, there are no more lines to watch.
                    self.active = false;
                    i += e;
                }
                Some(e) => {
                    self.end_line();
                    i += e + 1;
                }
            }
        }
        self.offset += bytes.len() as u64;
        Ok(())
    }

    fn end_line(&mut self) {
        let text = String::from_utf8_lossy(&self.start);
        let text = text.trim_start();
        let header_done = match self.format {
            Format::Ply => text.starts_with("end_header"),
            Format::Pcd => text.starts_with("DATA"),
            _ => false,
        };
        if header_done {
            self.active = false;
        }
        self.line += 1;
        self.line_len = 0;
        self.start.clear();
    }
}

/// Whether an STL file of `len` bytes starting with `head` is binary: its triangle count fits its length.
fn stl_is_binary(head: &[u8], len: Option<u64>) -> bool {
    match (head.get(80..84), len) {
        (Some(c), Some(len)) => {
            let n = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            84 + 50 * u64::from(n) == len
        }
        _ => !head.starts_with(b"solid"),
    }
}

/// Checks the text parts of bytes already in memory (as [`gather`] does while reading).
pub(crate) fn check_lines(path: &Path, format: Format, data: &[u8]) -> Result<(), Error> {
    let binary_stl = stl_is_binary(data, Some(data.len() as u64));
    LineGuard::new(format, binary_stl).feed(path, data)
}

/// Reads every byte of `reader`, a file of `format` that should be `len` bytes long if known.
///
/// Memory stays bounded for hostile input: at most 64 MiB is reserved from `len`, and a text line
/// longer than [`MAX_LINE_BYTES`] stops the read. A reader that gives fewer or more bytes than
/// `len` (a file truncated or grown while it was read) is an error.
pub(crate) fn gather(
    path: &Path,
    format: Format,
    reader: impl Read,
    len: Option<u64>,
) -> Result<Vec<u8>, Error> {
    let io = |e: std::io::Error| Error::io(path, e);
    // Read one byte past the stated length, to see a file that grew.
    let mut reader = reader.take(len.map_or(u64::MAX, |l| l.saturating_add(1)));
    let mut data: Vec<u8> = Vec::with_capacity(len.unwrap_or(0).min(MAX_RESERVE) as usize);
    let mut chunk = vec![0u8; CHUNK];
    let mut guard: Option<LineGuard> = None;
    loop {
        let got = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(io(e)),
        };
        let start = data.len();
        data.extend_from_slice(&chunk[..got]);
        if guard.is_none() && (data.len() >= 84 || format != Format::Stl) {
            let mut g = LineGuard::new(format, stl_is_binary(&data, len));
            g.feed(path, &data[..start])?;
            guard = Some(g);
        }
        if let Some(g) = &mut guard {
            g.feed(path, &data[start..])?;
        }
    }
    if guard.is_none() {
        check_lines(path, format, &data)?;
    }
    let got = data.len() as u64;
    if let Some(len) = len
        && got != len
    {
        let what = if got > len {
            "more were read".to_string()
        } else {
            format!("only {got} read")
        };
        return Err(Error::parse(
            path,
            Place::Byte(got.min(len)),
            format!("the file changed while it was read: it had {len} bytes when opened, {what}"),
        ));
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("t.xyz")
    }

    #[test]
    fn a_long_line_stops_the_read() {
        let long = vec![b'1'; MAX_LINE_BYTES + 10];
        let err = gather(p(), Format::Xyz, &long[..], None).unwrap_err();
        assert!(
            err.to_string().contains("t.xyz: line 1: line is longer"),
            "{err}"
        );
        let mut ok = vec![b'1'; MAX_LINE_BYTES - 1];
        ok.push(b'\n');
        ok.extend_from_slice(&long[..MAX_LINE_BYTES - 1]);
        assert_eq!(
            gather(p(), Format::Xyz, &ok[..], None).unwrap().len(),
            ok.len()
        );
    }

    #[test]
    fn a_binary_body_after_the_header_is_not_lines() {
        let mut ply = b"ply\nformat binary_little_endian 1.0\nend_header\n".to_vec();
        ply.extend(std::iter::repeat_n(7u8, 3 * MAX_LINE_BYTES));
        gather(Path::new("a.ply"), Format::Ply, &ply[..], None).unwrap();
        let mut pcd = b"# .PCD\nPOINTS 1\nDATA binary\n".to_vec();
        pcd.extend(std::iter::repeat_n(7u8, 3 * MAX_LINE_BYTES));
        gather(Path::new("a.pcd"), Format::Pcd, &pcd[..], None).unwrap();
        let mut stl = b"solid binary".to_vec();
        stl.resize(80, b' ');
        stl.extend_from_slice(&60_000u32.to_le_bytes());
        stl.resize(84 + 3_000_000, 7);
        let len = Some(stl.len() as u64);
        gather(Path::new("a.stl"), Format::Stl, &stl[..], len).unwrap();
    }

    #[test]
    fn a_length_change_is_an_error() {
        let data = b"1 2 3\n4 5 6\n";
        let err = gather(p(), Format::Xyz, &data[..], Some(20)).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("changed while it was read"), "{text}");
        assert!(
            text.contains("20 bytes when opened, only 12 read"),
            "{text}"
        );
        let err = gather(p(), Format::Xyz, &data[..], Some(6)).unwrap_err();
        assert!(
            err.to_string()
                .contains("6 bytes when opened, more were read"),
            "{err}"
        );
        assert_eq!(gather(p(), Format::Xyz, &data[..], Some(12)).unwrap(), data);
    }
}
