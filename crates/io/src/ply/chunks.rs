//! Reading a binary PLY's vertices a chunk at a time from the open file, through the same
//! fixed-layout decoder as the whole-file reader (so the points are the same, bit for bit).

use super::body::Binary;
use super::header::{self, Element, Encoding};
use super::vertex::{Layout, fixed_layout, read_vertices_fixed};
use crate::{Error, Loaded, Place};
use cellscan_cloud::PointCloud;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// How much of the file is read to find the header (a longer header is read by the whole-file path).
const HEAD_BYTES: usize = 1 << 20;

/// An open binary PLY whose vertex element is read in chunks.
pub(crate) struct PlyChunks {
    path: PathBuf,
    file: File,
    big_endian: bool,
    /// The vertex element, its count set to each chunk's as it is decoded.
    element: Element,
    layout: Layout,
    offsets: Vec<(usize, header::Scalar)>,
    stride: usize,
    count: u64,
    done: u64,
    /// File offset of the next vertex.
    pos: u64,
    file_len: u64,
    buf: Vec<u8>,
}

impl PlyChunks {
    /// Opens `path` for chunked reading; `Ok(None)` when the file is not one the chunked path reads
    /// (text, a vertex element with lists, faces, an unknown element with lists before the vertices,
    /// a header longer than 1 MiB): the whole-file reader takes those.
    ///
    /// # Errors
    /// [`Error::Io`], and the header errors of the whole-file reader.
    pub(crate) fn open(path: &Path) -> Result<Option<Self>, Error> {
        let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let mut head = Vec::with_capacity(HEAD_BYTES.min(file_len as usize));
        (&mut file)
            .take(HEAD_BYTES as u64)
            .read_to_end(&mut head)
            .map_err(|e| Error::io(path, e))?;
        if !head.windows(10).any(|w| w == b"end_header") {
            return Ok(None);
        }
        let header = header::parse_head(path, &head, file_len as usize)?;
        let big_endian = match header.encoding {
            Encoding::Ascii => return Ok(None),
            Encoding::BinaryLe => false,
            Encoding::BinaryBe => true,
        };
        let Some(at) = header.elements.iter().position(|e| e.name == "vertex") else {
            return Ok(None);
        };
        if header
            .elements
            .iter()
            .any(|e| e.name == "face" && e.count > 0)
        {
            return Ok(None);
        }
        let mut skip = 0u64;
        for e in &header.elements[..at] {
            match e.fixed_size() {
                Some(size) => skip = skip.saturating_add(e.count.saturating_mul(size as u64)),
                None => return Ok(None),
            }
        }
        let element = header.elements[at].clone();
        let Some(offsets) = fixed_layout(&element) else {
            return Ok(None);
        };
        let layout = Layout::of(path, &element)?;
        let stride = offsets.iter().map(|(_, ty)| ty.size()).sum();
        let pos = (header.body_start as u64).saturating_add(skip);
        file.seek(SeekFrom::Start(pos))
            .map_err(|e| Error::io(path, e))?;
        Ok(Some(Self {
            path: path.to_path_buf(),
            file,
            big_endian,
            count: element.count,
            element,
            layout,
            offsets,
            stride,
            done: 0,
            pos,
            file_len,
            buf: Vec::new(),
        }))
    }

    /// The vertices the header declares.
    pub(crate) fn count(&self) -> u64 {
        self.count
    }

    /// The vertices read so far.
    pub(crate) fn done(&self) -> u64 {
        self.done
    }

    /// The file's length and the offset reached, in bytes.
    pub(crate) fn bytes(&self) -> (u64, u64) {
        (self.file_len, self.pos)
    }

    /// The next at most `max_points` vertices, `None` after the last.
    ///
    /// # Errors
    /// [`Error::Parse`] at the byte where the file ends early (it changed since the header was
    /// checked), [`Error::Io`].
    pub(crate) fn next_chunk(&mut self, max_points: usize) -> Option<Result<PointCloud, Error>> {
        let left = self.count - self.done;
        if left == 0 {
            return None;
        }
        let n = left.min(max_points.max(1) as u64) as usize;
        Some(self.read(n))
    }

    fn read(&mut self, n: usize) -> Result<PointCloud, Error> {
        let len = n.saturating_mul(self.stride);
        self.buf.resize(len, 0);
        if let Err(e) = self.file.read_exact(&mut self.buf) {
            // Nothing more is read after an error.
            self.done = self.count;
            if e.kind() != std::io::ErrorKind::UnexpectedEof {
                return Err(Error::io(&self.path, e));
            }
            return Err(Error::parse(
                &self.path,
                Place::Byte(self.pos),
                format!(
                    "{} {} of {}: the file ends before the vertices do (it is {} bytes now: it was changed while being read)",
                    self.element.name,
                    self.done,
                    self.count,
                    std::fs::metadata(&self.path).map_or(0, |m| m.len())
                ),
            ));
        }
        self.element.count = n as u64;
        let vertices = if self.big_endian {
            let mut body = Binary::<true> {
                data: &self.buf,
                pos: 0,
            };
            read_vertices_fixed(
                &self.path,
                &mut body,
                &self.element,
                &self.layout,
                &self.offsets,
            )
        } else {
            let mut body = Binary::<false> {
                data: &self.buf,
                pos: 0,
            };
            read_vertices_fixed(
                &self.path,
                &mut body,
                &self.element,
                &self.layout,
                &self.offsets,
            )
        }?;
        let mut loaded = Loaded::default();
        vertices.into_loaded(&mut loaded);
        self.done += n as u64;
        self.pos += len as u64;
        Ok(loaded.cloud)
    }
}
