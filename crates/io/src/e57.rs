//! ASTM E57 laser-scan files, through the pure-Rust `e57` crate.
//!
//! Reading takes every scan (`data3D` child) in the file, moves it by its pose into the file frame
//! and concatenates them. Cartesian and spherical coordinates are both read (spherical ones are
//! converted); points whose coordinates are flagged invalid or direction-only are skipped. Colors
//! and intensities are normalised to `[0, 1]` by the scan's limits (the crate's default); they are
//! kept only when every scan has them, and a point whose color or intensity is flagged invalid gets 0.
//!
//! Before the crate sees the file, the 48-byte header is checked against the bytes that are really
//! there (signature, version, length, page size, XML section) and every page's CRC is verified, so
//! garbage and truncated files are errors naming the byte, not allocations sized by hostile numbers.

use crate::{Error, Loaded, Place, WriteOptions};
use cellscan_cloud::PointCloud;
use cellscan_geom::Point3f;
use e57::{
    CartesianCoordinate, E57Reader, E57Writer, Record, RecordDataType, RecordName, RecordValue,
};
use std::io::{BufWriter, Cursor, Write};
use std::path::Path;

const HEADER_LEN: usize = 48;

/// Checks the E57 header fields against the file's real size.
fn check_header(path: &Path, data: &[u8]) -> Result<(), Error> {
    let bad = |at: u64, m: String| Error::parse(path, Place::Byte(at), m);
    if data.is_empty() {
        return Err(bad(0, "empty file".into()));
    }
    if data.len() < HEADER_LEN || &data[..8] != b"ASTM-E57" {
        return Err(bad(
            0,
            "not an E57 file (no `ASTM-E57` signature in a 48-byte header)".into(),
        ));
    }
    let u64_at = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&data[o..o + 8]);
        u64::from_le_bytes(b)
    };
    let major = u32::from_le_bytes([data[8], data[9], data[10], data[11]]);
    if major != 1 {
        return Err(bad(
            8,
            format!("E57 major version {major}, only version 1 is read"),
        ));
    }
    let (length, xml_offset, xml_length, page) = (u64_at(16), u64_at(24), u64_at(32), u64_at(40));
    let actual = data.len() as u64;
    if length != actual {
        return Err(bad(
            16,
            format!("header says the file has {length} bytes, it has {actual} (truncated?)"),
        ));
    }
    if !(64..=1 << 20).contains(&page) || !page.is_power_of_two() || !actual.is_multiple_of(page) {
        return Err(bad(
            40,
            format!("page size {page} is not valid for a file of {actual} bytes"),
        ));
    }
    if xml_offset >= actual || xml_length > actual {
        return Err(bad(
            24,
            format!("XML section at {xml_offset} ({xml_length} bytes) is past the end at {actual}"),
        ));
    }
    E57Reader::validate_crc(Cursor::new(data)).map_err(|e| bad(0, format!("E57 pages: {e}")))?;
    Ok(())
}

/// Reads a E57 file's bytes.
pub(crate) fn read(path: &Path, data: &[u8]) -> Result<Loaded, Error> {
    check_header(path, data)?;
    let section = |s: String, e: e57::Error| Error::parse(path, Place::Section(s), e.to_string());
    let mut reader = E57Reader::new(Cursor::new(data)).map_err(|e| section("XML".into(), e))?;
    let scans = reader.pointclouds();
    let with_colors = !scans.is_empty() && scans.iter().all(e57::PointCloud::has_color);
    let with_intensity = !scans.is_empty() && scans.iter().all(e57::PointCloud::has_intensity);
    // At least one bit per point: a larger count cannot be real.
    let total: u64 = scans.iter().map(|s| s.records).sum();
    if total > 8 * data.len() as u64 {
        return Err(Error::parse(
            path,
            Place::Section("data3D".into()),
            format!("{total} points cannot fit in {} bytes", data.len()),
        ));
    }
    // Reserve no more than the file could hold at 4 bytes a point; a count that passes the check
    // above but is still inflated then costs at most a few times the file's size.
    let cap = total.min(data.len() as u64 / 4) as usize;
    let mut positions = Vec::with_capacity(cap);
    let mut colors = Vec::with_capacity(if with_colors { cap } else { 0 });
    let mut intensities = Vec::with_capacity(if with_intensity { cap } else { 0 });
    for (i, scan) in scans.iter().enumerate() {
        let name = || format!("data3D/{i}");
        let mut points = reader
            .pointcloud_simple(scan)
            .map_err(|e| section(name(), e))?;
        points.intensity_to_color(false);
        for p in points {
            let p = p.map_err(|e| section(name(), e))?;
            let CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                continue;
            };
            positions.push(Point3f::new(x as f32, y as f32, z as f32));
            if with_colors {
                colors.push(p.color.map_or([0.0; 3], |c| [c.red, c.green, c.blue]));
            }
            if with_intensity {
                intensities.push(p.intensity.unwrap_or(0.0));
            }
        }
    }
    Ok(Loaded {
        cloud: PointCloud {
            positions,
            colors: with_colors.then_some(colors),
            intensities: with_intensity.then_some(intensities),
            ..PointCloud::default()
        },
        ..Loaded::default()
    })
}

/// A GUID made from the content, so the same cloud gives the same file.
fn content_guid(cloud: &PointCloud) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in &cloud.positions {
        for c in p.iter() {
            h = (h ^ u64::from(c.to_bits())).wrapping_mul(0x100_0000_01b3);
        }
    }
    h ^= cloud.len() as u64;
    format!(
        "{{cellscan-{:08x}-{:04x}-{:012x}}}",
        h >> 32,
        (h >> 16) & 0xffff,
        h & 0xffff
    )
}

fn single(name: RecordName, min: Option<f32>, max: Option<f32>) -> Record {
    Record {
        name,
        data_type: RecordDataType::Single { min, max },
    }
}

fn to_io(e: e57::Error) -> std::io::Error {
    std::io::Error::other(format!("E57: {e}"))
}

/// Writes a E57 file with one scan: `f32` positions, and colors and intensities when present.
///
/// Colors are written as floats limited to `[0, 1]`. Intensities are floats whose limits are their
/// range widened to hold `[0, 1]`, so intensities already in `[0, 1]` read back unchanged.
pub(crate) fn write(
    w: &mut BufWriter<std::fs::File>,
    cloud: &PointCloud,
    _opts: &WriteOptions,
) -> std::io::Result<()> {
    let mut proto = vec![
        single(RecordName::CartesianX, None, None),
        single(RecordName::CartesianY, None, None),
        single(RecordName::CartesianZ, None, None),
    ];
    if cloud.colors.is_some() {
        for name in [
            RecordName::ColorRed,
            RecordName::ColorGreen,
            RecordName::ColorBlue,
        ] {
            proto.push(single(name, Some(0.0), Some(1.0)));
        }
    }
    if let Some(values) = &cloud.intensities {
        let (lo, hi) = values
            .iter()
            .fold((0.0f32, 1.0f32), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        proto.push(single(RecordName::Intensity, Some(lo), Some(hi)));
    }
    // The crate needs Read + Write + Seek; build the file in memory, then copy it out.
    let guid = content_guid(cloud);
    let mut bytes = Cursor::new(Vec::new());
    let mut e57 = E57Writer::new(&mut bytes, &guid).map_err(to_io)?;
    {
        let mut scan = e57
            .add_pointcloud(&format!("{guid}-scan0"), proto)
            .map_err(to_io)?;
        for (i, p) in cloud.positions.iter().enumerate() {
            let mut values = vec![
                RecordValue::Single(p.x),
                RecordValue::Single(p.y),
                RecordValue::Single(p.z),
            ];
            if let Some(colors) = &cloud.colors {
                values.extend(colors[i].map(|c| RecordValue::Single(c.clamp(0.0, 1.0))));
            }
            if let Some(values_i) = &cloud.intensities {
                values.push(RecordValue::Single(values_i[i]));
            }
            scan.add_point(values).map_err(to_io)?;
        }
        scan.finalize().map_err(to_io)?;
    }
    e57.finalize().map_err(to_io)?;
    drop(e57);
    w.write_all(bytes.get_ref())
}
