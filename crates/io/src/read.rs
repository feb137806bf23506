//! Reading any supported file: the format dispatch and what every reader shares (units, invalid points).

use crate::{Error, Format, Loaded, ReadOptions};
use cellscan_cloud::{PointCloud, TriMesh};
use std::path::Path;

/// Reads a cloud or mesh file, by extension.
///
/// Coordinates are scaled from `opts.unit` to metres. Points with a NaN or infinite coordinate are
/// dropped and counted (`Loaded::invalid_points`), kept with `opts.keep_invalid`, or an error with
/// `opts.strict`. A mesh vertex that is not finite is always an error, since faces refer to it.
///
/// # Errors
/// [`Error::Io`] for a missing file or a directory, [`Error::UnknownFormat`], and the format's own
/// [`Error::Parse`] errors naming the line or byte offset.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Loaded, Error> {
    let format = Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    if path.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::other("is a directory, not a file"),
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let data = crate::source::gather(path, format, file, Some(len))?;
    read_bytes_as(format, path, &data, opts)
}

/// Reads a file from `reader`, its format told by `path`'s extension, which also names it in errors;
/// `len` is the file's length if known. [`read`] is this on the opened file.
///
/// Memory stays bounded by the real content: a text line (or a text header's line) longer than
/// [`crate::MAX_LINE_BYTES`] stops the read, and a reader that ends before `len` bytes or goes on
/// past them (a file truncated or grown while it was read) is an error.
///
/// # Errors
/// As [`read`].
pub fn read_from(
    path: &Path,
    reader: impl std::io::Read,
    len: Option<u64>,
    opts: &ReadOptions,
) -> Result<Loaded, Error> {
    let format = Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let data = crate::source::gather(path, format, reader, len)?;
    read_bytes_as(format, path, &data, opts)
}

/// Reads a file's bytes already in memory, its format told by `path`'s extension, which also names
/// the file in errors. [`read`] is this after reading the file.
///
/// # Errors
/// As [`read`], without the [`Error::Io`] ones.
pub fn read_bytes(path: &Path, data: &[u8], opts: &ReadOptions) -> Result<Loaded, Error> {
    let format = Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    crate::source::check_lines(path, format, data)?;
    read_bytes_as(format, path, data, opts)
}

fn read_bytes_as(
    format: Format,
    path: &Path,
    data: &[u8],
    opts: &ReadOptions,
) -> Result<Loaded, Error> {
    let mut loaded = match format {
        Format::Ply => crate::ply::read(path, data)?,
        Format::Pcd => crate::pcd::read(path, data)?,
        Format::Xyz => crate::xyz::read(path, data)?,
        Format::Stl => crate::stl::read(path, data)?,
        Format::Obj => crate::obj::read(path, data)?,
        Format::E57 => crate::e57::read(path, data)?,
    };
    loaded.format = Some(format);
    handle_invalid(path, &mut loaded, opts)?;
    scale_to_metres(&mut loaded.cloud, opts.scale());
    Ok(loaded)
}

/// Reads a file as a point cloud (a mesh file gives its vertices). See [`read`].
///
/// # Errors
/// As [`read`].
pub fn read_cloud(path: &Path, opts: &ReadOptions) -> Result<PointCloud, Error> {
    Ok(read(path, opts)?.cloud)
}

/// Reads a file as a triangle mesh. See [`read`].
///
/// # Errors
/// As [`read`], and [`Error::NotAMesh`] when the file has no faces.
pub fn read_mesh(path: &Path, opts: &ReadOptions) -> Result<TriMesh, Error> {
    let loaded = read(path, opts)?;
    if !loaded.is_mesh() {
        return Err(Error::NotAMesh {
            path: path.to_path_buf(),
        });
    }
    Ok(loaded.into_mesh())
}

fn is_finite(p: &cellscan_geom::Point3f) -> bool {
    p.iter().all(|c| c.is_finite())
}

fn handle_invalid(path: &Path, loaded: &mut Loaded, opts: &ReadOptions) -> Result<(), Error> {
    let positions = &loaded.cloud.positions;
    let Some(first) = positions.iter().position(|p| !is_finite(p)) else {
        return Ok(());
    };
    let count = positions.iter().filter(|p| !is_finite(p)).count();
    if opts.strict || loaded.is_mesh() {
        return Err(Error::InvalidPoints {
            path: path.to_path_buf(),
            count,
            first,
        });
    }
    if opts.keep_invalid {
        return Ok(());
    }
    let mask: Vec<bool> = positions.iter().map(is_finite).collect();
    loaded.cloud = loaded
        .cloud
        .select_mask(&mask)
        .expect("the mask is built from the cloud itself");
    loaded.invalid_points = count;
    loaded.grid = None;
    Ok(())
}

fn scale_to_metres(cloud: &mut PointCloud, scale: f64) {
    if scale == 1.0 {
        return;
    }
    let s = scale as f32;
    for p in &mut cloud.positions {
        *p *= s;
    }
    if let Some(covs) = &mut cloud.covariances {
        for c in covs.iter_mut() {
            *c *= s * s;
        }
    }
}
