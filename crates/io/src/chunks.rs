//! Reading a point cloud a chunk at a time, for scans too big to hold twice (the file's bytes and the
//! decoded cloud): binary PLY files are read from disk chunk by chunk; other files are read whole
//! and given as one chunk.

use crate::ply::PlyChunks;
use crate::{Error, Format, Place, ReadOptions};
use cellscan_cloud::PointCloud;
use std::path::{Path, PathBuf};

/// Points per chunk when the caller has no better idea: 1 Mi points, 12-40 MB a chunk.
pub const DEFAULT_CHUNK_POINTS: usize = 1 << 20;

enum Source {
    Ply(PlyChunks),
    Whole(Option<PointCloud>, u64),
}

/// The chunks of a point cloud file, in file order, each scaled to metres and with its invalid
/// points handled as [`crate::read`] does. An iterator of `Result<PointCloud, Error>`; it ends
/// after the first error.
pub struct CloudChunks {
    path: PathBuf,
    source: Source,
    opts: ReadOptions,
    chunk_points: usize,
    /// Points read so far (valid and invalid).
    seen: u64,
    invalid: usize,
    failed: bool,
}

/// Opens `path` to read its points in chunks of at most `chunk_points`.
///
/// Binary PLY point clouds (a vertex element without lists, no faces) are read from the file a chunk
/// at a time, with the same decoder as [`crate::read`]: concatenated, the chunks are the cloud
/// [`crate::read_cloud`] gives. Any other file (text PLY, meshes, PCD, XYZ, E57, ...) is read whole by
/// [`crate::read_cloud`] and comes as one chunk.
///
/// Invalid points (a NaN or infinite coordinate) are dropped and counted
/// ([`CloudChunks::invalid_points`]), kept with `opts.keep_invalid`, or an
/// [`Error::InvalidPoints`] with `opts.strict` (counting the invalid points of the chunk where the
/// first one is).
///
/// # Errors
/// As [`crate::read`]: [`Error::Io`], [`Error::UnknownFormat`], the header's [`Error::Parse`] errors
/// here, the body's from the chunks.
pub fn read_cloud_chunks(
    path: &Path,
    opts: &ReadOptions,
    chunk_points: usize,
) -> Result<CloudChunks, Error> {
    let format = Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let ply = match format {
        Format::Ply if !path.is_dir() => PlyChunks::open(path)?,
        _ => None,
    };
    let (source, invalid) = match ply {
        Some(p) => (Source::Ply(p), 0),
        None => {
            let loaded = crate::read(path, opts)?;
            let len = std::fs::metadata(path).map_or(0, |m| m.len());
            (
                Source::Whole(Some(loaded.cloud), len),
                loaded.invalid_points,
            )
        }
    };
    Ok(CloudChunks {
        path: path.to_path_buf(),
        source,
        opts: *opts,
        chunk_points: chunk_points.max(1),
        seen: 0,
        invalid,
        failed: false,
    })
}

impl CloudChunks {
    /// Whether the file is read from disk chunk by chunk (`false`: it was read whole, one chunk).
    pub fn is_streamed(&self) -> bool {
        matches!(self.source, Source::Ply(_))
    }

    /// The points the file holds (as its header declares, invalid ones included), when known.
    pub fn total_points(&self) -> u64 {
        match &self.source {
            Source::Ply(p) => p.count(),
            Source::Whole(c, _) => c.as_ref().map_or(self.seen, |c| self.seen + c.len() as u64),
        }
    }

    /// `(file length, bytes read so far)`, for a progress bar.
    pub fn bytes(&self) -> (u64, u64) {
        match &self.source {
            Source::Ply(p) => p.bytes(),
            Source::Whole(c, len) => (*len, if c.is_some() { 0 } else { *len }),
        }
    }

    /// Points dropped so far because a coordinate was NaN or infinite.
    pub fn invalid_points(&self) -> usize {
        self.invalid
    }

    /// Drops, keeps or rejects the invalid points of a chunk whose first point is point `first` of
    /// the file, and scales it to metres.
    fn finish_chunk(&mut self, mut cloud: PointCloud, first: u64) -> Result<PointCloud, Error> {
        let ok = |p: &cellscan_geom::Point3f| p.iter().all(|c| c.is_finite());
        if let Some(at) = cloud.positions.iter().position(|p| !ok(p)) {
            let count = cloud.positions.iter().filter(|p| !ok(p)).count();
            if self.opts.strict {
                return Err(Error::InvalidPoints {
                    path: self.path.clone(),
                    count,
                    first: (first as usize).saturating_add(at),
                });
            }
            if !self.opts.keep_invalid {
                let mask: Vec<bool> = cloud.positions.iter().map(ok).collect();
                cloud = cloud.select_mask(&mask).map_err(|e| {
                    Error::parse(&self.path, Place::Byte(0), format!("dropping points: {e}"))
                })?;
                self.invalid += count;
            }
        }
        let scale = self.opts.scale();
        if scale != 1.0 {
            let s = scale as f32;
            for p in &mut cloud.positions {
                *p *= s;
            }
        }
        Ok(cloud)
    }
}

impl Iterator for CloudChunks {
    type Item = Result<PointCloud, Error>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let first = self.seen;
        let item = match &mut self.source {
            Source::Whole(c, _) => {
                let c = c.take()?;
                self.seen += c.len() as u64;
                // Read whole by `crate::read`: invalid points and units are already handled.
                return Some(Ok(c));
            }
            Source::Ply(p) => {
                let item = p.next_chunk(self.chunk_points)?;
                self.seen = p.done();
                item
            }
        };
        let item = item.and_then(|c| self.finish_chunk(c, first));
        self.failed = item.is_err();
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Encoding, WriteOptions, write_cloud};
    use cellscan_geom::{LengthUnit, Point3f, Vec3f};

    fn cloud(n: usize) -> PointCloud {
        PointCloud {
            positions: (0..n)
                .map(|i| Point3f::new(i as f32 * 0.5, -(i as f32), 1.0 / (i as f32 + 1.0)))
                .collect(),
            normals: Some((0..n).map(|_| Vec3f::z()).collect()),
            colors: Some(
                (0..n)
                    .map(|i| [(i % 256) as f32 / 255.0, 0.0, 1.0])
                    .collect(),
            ),
            intensities: Some((0..n).map(|i| i as f32).collect()),
            ..PointCloud::default()
        }
    }

    fn concat(chunks: CloudChunks) -> (PointCloud, usize) {
        let mut all = PointCloud::default();
        let mut n = 0;
        for c in chunks {
            all.concatenate(&c.unwrap());
            n += 1;
        }
        (all, n)
    }

    #[test]
    fn chunks_concatenate_to_the_whole_read() {
        let dir = tempfile::tempdir().unwrap();
        let c = cloud(1000);
        for (name, encoding, streamed) in [
            ("a.ply", Encoding::Binary, true),
            ("b.ply", Encoding::Ascii, false),
            ("c.pcd", Encoding::Binary, false),
        ] {
            let path = dir.path().join(name);
            let wo = WriteOptions {
                encoding,
                unit: Some(LengthUnit::Millimetre),
            };
            write_cloud(&path, &c, &wo).unwrap();
            let opts = ReadOptions {
                unit: Some(LengthUnit::Millimetre),
                ..ReadOptions::default()
            };
            let whole = crate::read_cloud(&path, &opts).unwrap();
            let chunks = read_cloud_chunks(&path, &opts, 300).unwrap();
            assert_eq!(chunks.is_streamed(), streamed, "{name}");
            assert_eq!(chunks.total_points(), 1000);
            let (all, n) = concat(chunks);
            assert_eq!(n, if streamed { 4 } else { 1 });
            assert_eq!(all, whole, "{name}");
        }
    }

    #[test]
    fn invalid_points_and_truncation() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nan.ply");
        let mut c = cloud(10);
        c.positions[7].y = f32::NAN;
        write_cloud(&path, &c, &WriteOptions::default()).unwrap();
        let opts = ReadOptions::default();
        let mut chunks = read_cloud_chunks(&path, &opts, 4).unwrap();
        let lens: Vec<usize> = chunks.by_ref().map(|c| c.unwrap().len()).collect();
        assert_eq!((lens, chunks.invalid_points()), (vec![4, 3, 2], 1));
        let strict = ReadOptions {
            strict: true,
            ..opts
        };
        let got: Vec<_> = read_cloud_chunks(&path, &strict, 4).unwrap().collect();
        assert!(matches!(
            got.as_slice(),
            [
                Ok(_),
                Err(Error::InvalidPoints {
                    first: 7,
                    count: 1,
                    ..
                })
            ]
        ));
        // Cut the file after the header was checked: the chunk that runs past the end is an error.
        let mut chunks = read_cloud_chunks(&path, &opts, 4).unwrap();
        let len = std::fs::metadata(&path).unwrap().len();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(len - 20)
            .unwrap();
        let got: Vec<_> = chunks.by_ref().collect();
        assert_eq!(got.len(), 3);
        assert!(matches!(
            got[2],
            Err(Error::Parse {
                place: Place::Byte(_),
                ..
            })
        ));
        // And a file cut before opening fails at the header's count check.
        assert!(read_cloud_chunks(&path, &opts, 4).is_err());
    }
}
