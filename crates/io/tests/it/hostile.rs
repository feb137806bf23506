//! Hostile inputs: headers that claim 2^40 points, a 1 GB line, LZF streams that expand past their
//! stated size, STL counts that disagree with the length, files that change while they are read.
//! Each must be a clear error (file, place, what is wrong) in bounded time and memory, never a panic.

use cellscan_io::{Error, MAX_LINE_BYTES, Place, ReadOptions, read, read_bytes, read_from};
use std::io::{Read, Write};
use std::path::Path;

const TERA: u64 = 1 << 40;

fn parse_err(r: Result<cellscan_io::Loaded, Error>) -> (Place, String) {
    match r {
        Err(Error::Parse { place, message, .. }) => (place, message),
        Err(e) => panic!("expected a parse error, got {e}"),
        Ok(l) => panic!("expected an error, read {} points", l.cloud.len()),
    }
}

fn bytes(name: &str, data: &[u8]) -> (Place, String) {
    parse_err(read_bytes(Path::new(name), data, &ReadOptions::default()))
}

#[test]
fn ply_claiming_2_40_vertices() {
    for enc in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let data = format!(
            "ply\nformat {enc} 1.0\nelement vertex {TERA}\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"
        );
        let (place, m) = bytes("big.ply", data.as_bytes());
        assert_eq!(place, Place::Line(3), "{enc}: {m}");
        assert!(
            m.contains(&TERA.to_string()) && m.contains("follow the header"),
            "{m}"
        );
    }
    // A face list whose count is 2^40: each face needs at least its count byte.
    let data = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face {TERA}\nproperty list uchar int vertex_indices\nend_header\n"
    );
    let mut data = data.into_bytes();
    data.extend_from_slice(&[0u8; 12]);
    let (place, m) = bytes("faces.ply", &data);
    assert_eq!(place, Place::Line(7), "{m}");
}

#[test]
fn pcd_claiming_2_40_points() {
    let head = |w: u64, h: u64, points: u64, data: &str| {
        format!(
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
        )
    };
    for data in ["ascii", "binary", "binary_compressed"] {
        let mut file = head(TERA, 1, TERA, data).into_bytes();
        file.extend_from_slice(&[0u8; 64]);
        let (_, m) = bytes("big.pcd", &file);
        assert!(m.contains(&TERA.to_string()), "{data}: {m}");
    }
    // WIDTH x HEIGHT overflowing 64 bits.
    let (place, m) = bytes("grid.pcd", head(1 << 40, 1 << 40, 1, "binary").as_bytes());
    assert_eq!(place, Place::Line(10), "{m}");
    assert!(
        m.contains("WIDTH 1099511627776 x HEIGHT 1099511627776"),
        "{m}"
    );
    assert!(m.contains("too large"), "{m}");
}

/// A `binary_compressed` PCD of one xyz point whose LZF stream is `lzf`, stating `unpacked` bytes.
fn compressed_pcd(unpacked: u32, lzf: &[u8]) -> Vec<u8> {
    let mut f = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n".to_vec();
    f.extend_from_slice(&(lzf.len() as u32).to_le_bytes());
    f.extend_from_slice(&unpacked.to_le_bytes());
    f.extend_from_slice(lzf);
    f
}

#[test]
fn lzf_streams_that_decode_past_their_stated_size() {
    // A literal run of 12 bytes, then a back reference of 264 bytes: past the 12 stated.
    let mut lzf = vec![11u8];
    lzf.extend_from_slice(&[0u8; 12]);
    lzf.extend_from_slice(&[0xE0, 0xFF, 0x00]);
    let (place, m) = bytes("lzf.pcd", &compressed_pcd(12, &lzf));
    assert!(matches!(place, Place::Byte(_)), "{m}");
    assert!(
        m.contains("bad LZF stream") && m.contains("12 bytes"),
        "{m}"
    );
    // A literal run longer than the stated size.
    let mut lzf = vec![31u8];
    lzf.extend_from_slice(&[0u8; 32]);
    let (_, m) = bytes("lzf.pcd", &compressed_pcd(12, &lzf));
    assert!(m.contains("passes the stated size of 12 bytes"), "{m}");
    // A stream claiming 4 GB uncompressed for one point.
    let (_, m) = bytes("lzf.pcd", &compressed_pcd(u32::MAX, &[0u8; 2]));
    assert!(m.contains("4294967295"), "{m}");
    // A back reference before the start of the output.
    let (_, m) = bytes("lzf.pcd", &compressed_pcd(12, &[0x20, 0x10]));
    assert!(m.contains("bad LZF stream"), "{m}");
}

#[test]
fn stl_counts_that_disagree_with_the_length() {
    let stl = |count: u32, facets: usize| {
        let mut f = vec![b' '; 80];
        f.extend_from_slice(&count.to_le_bytes());
        f.extend(std::iter::repeat_n(1u8, 50 * facets));
        f
    };
    for (count, facets) in [(u32::MAX, 1), (2, 1), (1, 3), (0, 1)] {
        let (place, m) = bytes("bad.stl", &stl(count, facets));
        assert_eq!(place, Place::Byte(80), "{m}");
        assert!(
            m.contains(&format!("says {count} triangles"))
                && m.contains(&format!("{} bytes", 84 + 50 * facets)),
            "{m}"
        );
    }
    // The same through a file on disk.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("short.stl");
    std::fs::write(&p, stl(1000, 999)).unwrap();
    let err = read(&p, &ReadOptions::default()).unwrap_err().to_string();
    assert!(
        err.contains("short.stl: byte 80: binary STL header says 1000 triangles"),
        "{err}"
    );
}

/// CRC-32C, as E57 pages carry it (big endian in each 1024-byte page's last 4 bytes).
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

/// `e57` (1024-byte pages, its XML section last) with `from` replaced by `to` in its XML: the
/// logical bytes are re-paged with new checksums and the header's lengths updated.
fn edit_e57_xml(e57: &[u8], from: &str, to: &str) -> Vec<u8> {
    let u64_at = |d: &[u8], o: usize| u64::from_le_bytes(d[o..o + 8].try_into().unwrap());
    let (xml_offset, xml_len) = (u64_at(e57, 24) as usize, u64_at(e57, 32) as usize);
    let mut logical: Vec<u8> = e57.chunks(1024).flat_map(|p| p[..1020].to_vec()).collect();
    let xml_at = xml_offset / 1024 * 1020 + xml_offset % 1024;
    let xml = String::from_utf8(logical[xml_at..xml_at + xml_len].to_vec()).unwrap();
    assert!(xml.contains(from), "{from} is not in the XML");
    let xml = xml.replacen(from, to, 1);
    logical.truncate(xml_at);
    logical.extend_from_slice(xml.as_bytes());
    let pages = logical.len().div_ceil(1020);
    logical.resize(pages * 1020, 0);
    logical[32..40].copy_from_slice(&(xml.len() as u64).to_le_bytes());
    logical[16..24].copy_from_slice(&((pages * 1024) as u64).to_le_bytes());
    let mut out = Vec::with_capacity(pages * 1024);
    for page in logical.chunks(1020) {
        out.extend_from_slice(page);
        out.extend_from_slice(&crc32c(page).to_be_bytes());
    }
    out
}

#[test]
fn e57_claiming_2_40_records() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("small.e57");
    let cloud = cellscan_cloud::PointCloud::from_positions(vec![
        cellscan_geom::Point3f::new(1.0, 2.0, 3.0),
        cellscan_geom::Point3f::new(4.0, 5.0, 6.0),
    ]);
    cellscan_io::write_cloud(&p, &cloud, &cellscan_io::WriteOptions::default()).unwrap();
    let good = std::fs::read(&p).unwrap();
    // The edit itself is sound: an unchanged re-paging reads back.
    let same = edit_e57_xml(&good, "recordCount", "recordCount");
    let back = read_bytes(&p, &same, &ReadOptions::default()).unwrap();
    assert_eq!(back.cloud.len(), 2);
    let text = String::from_utf8_lossy(&good).into_owned();
    let at = text
        .find("recordCount=\"")
        .expect("the XML gives a recordCount");
    let len = text[at + 13..].find('"').unwrap();
    let field = &text[at..at + 13 + len + 1];
    let hostile = format!("recordCount=\"{TERA}\"");
    let (place, m) = bytes("big.e57", &edit_e57_xml(&good, field, &hostile));
    assert_eq!(place, Place::Section("data3D".into()), "{m}");
    assert!(m.contains(&format!("{TERA} points cannot fit")), "{m}");
}

/// Bytes made on demand: `head`, then `fill` forever (or for `len` bytes in all).
struct Lazy {
    head: Vec<u8>,
    fill: u8,
    left: u64,
    given: u64,
}

impl Lazy {
    fn new(head: &[u8], fill: u8, len: u64) -> Self {
        Self {
            head: head.to_vec(),
            fill,
            left: len,
            given: 0,
        }
    }
}

impl Read for Lazy {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = (buf.len() as u64).min(self.left) as usize;
        for (i, b) in buf[..n].iter_mut().enumerate() {
            let at = self.given as usize + i;
            *b = self.head.get(at).copied().unwrap_or(self.fill);
        }
        self.left -= n as u64;
        self.given += n as u64;
        Ok(n)
    }
}

#[test]
fn a_1_gb_line_stops_at_the_line_cap() {
    const GB: u64 = 1 << 30;
    for (name, head, line) in [
        ("line.xyz", &b"1 2 3\n4 5 6 "[..], 2),
        ("line.csv", b"x,y,z\n", 2),
        ("line.obj", b"v 0 0 0\nf 1", 2),
        ("line.ply", b"ply\nformat ascii 1.0\ncomment ", 3),
        ("line.pcd", b"# .PCD v0.7\nFIELDS ", 2),
        ("line.stl", b"solid x\nfacet normal 0 0 1", 2),
    ] {
        let mut lazy = Lazy::new(head, b'7', GB);
        let r = read_from(
            Path::new(name),
            &mut lazy,
            Some(GB),
            &ReadOptions::default(),
        );
        let (place, m) = parse_err(r);
        assert_eq!(place, Place::Line(line), "{name}: {m}");
        assert!(m.contains("longer than 1 MiB"), "{name}: {m}");
        // It stopped within a chunk of the cap, not at the end of the gigabyte.
        assert!(
            lazy.given < (MAX_LINE_BYTES as u64) + (1 << 17),
            "{name}: read {}",
            lazy.given
        );
    }
    // A sparse 1 GB file on disk (no disk space used): NUL bytes on a text line.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("sparse.xyz");
    let mut f = std::fs::File::create(&p).unwrap();
    f.write_all(b"1 2 3\n").unwrap();
    f.set_len(GB).unwrap();
    drop(f);
    let err = read(&p, &ReadOptions::default()).unwrap_err().to_string();
    assert!(
        err.contains("sparse.xyz: line 2: line is longer than 1 MiB"),
        "{err}"
    );
}

#[test]
fn binary_bodies_are_not_capped_as_lines() {
    // A binary PLY of 200k points (2.4 MB with no newline after the header) reads whole.
    let n = 200_000u32;
    let mut f = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    )
    .into_bytes();
    for i in 0..n * 3 {
        f.extend_from_slice(&(i as f32 + 0.5).to_le_bytes());
    }
    let len = f.len() as u64;
    let l = read_from(
        Path::new("b.ply"),
        &f[..],
        Some(len),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(l.cloud.len(), n as usize);
}

/// A reader over a real file that truncates the file to `shrink_to` bytes after its first read.
struct Shrinking {
    file: std::fs::File,
    path: std::path::PathBuf,
    shrink_to: u64,
    reads: usize,
}

impl Read for Shrinking {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.reads == 1 {
            let other = std::fs::OpenOptions::new().write(true).open(&self.path)?;
            other.set_len(self.shrink_to)?;
        }
        self.reads += 1;
        self.file.read(buf)
    }
}

#[test]
fn a_file_that_shrinks_or_grows_while_read() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("moving.xyz");
    let text: String = (0..40_000).map(|i| format!("{i} 1 2\n")).collect();
    std::fs::write(&p, &text).unwrap();
    let file = std::fs::File::open(&p).unwrap();
    let len = file.metadata().unwrap().len();
    let shrinking = Shrinking {
        file,
        path: p.clone(),
        shrink_to: 100_000,
        reads: 0,
    };
    let (place, m) = parse_err(read_from(&p, shrinking, Some(len), &ReadOptions::default()));
    assert!(
        m.contains(&format!("it had {len} bytes when opened, only")),
        "{m}"
    );
    assert!(matches!(place, Place::Byte(b) if b < len), "{place:?}");
    // Grown: more bytes than the length it was opened with.
    let mut f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
    f.write_all(b"7 8 9\n").unwrap();
    let file = std::fs::File::open(&p).unwrap();
    let (_, m) = parse_err(read_from(&p, file, Some(1000), &ReadOptions::default()));
    assert!(m.contains("1000 bytes when opened, more were read"), "{m}");
    // Unchanged: read whole.
    std::fs::write(&p, &text).unwrap();
    let file = std::fs::File::open(&p).unwrap();
    let len = file.metadata().unwrap().len();
    let l = read_from(&p, file, Some(len), &ReadOptions::default()).unwrap();
    assert_eq!(l.cloud.len(), 40_000);
}
