//! Settings-type text files (JSON, TOML, YAML, pose and trajectory files, view sets, jobs) read whole,
//! with a size cap: such a file is kilobytes to megabytes, and a parser holds several times its size,
//! so a wrong path to a scan or a runaway writer must be an error, not an exhausted machine.

use crate::error::{Error, Place};
use std::io::Read;
use std::path::Path;

/// The largest text input read whole: 128 MiB (a paint path for a whole car body is ~20 MB).
pub const MAX_TEXT_FILE_BYTES: u64 = 128 << 20;

/// Reads `path` as UTF-8 text of at most [`MAX_TEXT_FILE_BYTES`].
///
/// # Errors
/// [`Error::Io`]; [`Error::Parse`] for a file over the cap (also one that grows past it while read) or
/// bytes that are not UTF-8 (at the first bad byte).
pub fn read_text_file(path: &Path) -> Result<String, Error> {
    read_text_file_capped(path, MAX_TEXT_FILE_BYTES)
}

fn read_text_file_capped(path: &Path, cap: u64) -> Result<String, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let too_big = |len: u64| {
        Error::parse(
            path,
            Place::Byte(cap),
            format!(
                "the file is {len} bytes; a text input (settings, poses, view set, job) is at most {cap} bytes"
            ),
        )
    };
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > cap {
        return Err(too_big(len));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > cap {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::parse(
            path,
            Place::Byte(e.utf8_error().valid_up_to() as u64),
            "not UTF-8 text",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("cellscan-text-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn reads_text_under_the_cap() {
        let path = temp("ok.json", b"{\"a\": 1}");
        assert_eq!(read_text_file(&path).unwrap(), "{\"a\": 1}");
    }

    #[test]
    fn refuses_a_file_over_the_cap_naming_it() {
        let path = temp("big.json", &[b' '; 65]);
        let e = read_text_file_capped(&path, 64).unwrap_err().to_string();
        assert!(e.contains("big.json") && e.contains("65 bytes"), "{e}");
        assert!(read_text_file_capped(&path, 65).is_ok());
    }

    #[test]
    fn refuses_a_sparse_gigabyte_without_reading_it() {
        let path = temp("sparse.toml", b"");
        let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(1 << 30).unwrap();
        let e = read_text_file(&path).unwrap_err().to_string();
        assert!(e.contains("1073741824 bytes"), "{e}");
    }

    #[test]
    fn names_the_first_byte_that_is_not_utf8() {
        let path = temp("bad.yml", b"abc\xffdef");
        let e = read_text_file(&path).unwrap_err().to_string();
        assert!(e.contains("byte 3") && e.contains("UTF-8"), "{e}");
    }

    #[test]
    fn a_missing_file_is_an_io_error() {
        let e = read_text_file(Path::new("/nonexistent/cellscan/x.json")).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e}");
    }
}
