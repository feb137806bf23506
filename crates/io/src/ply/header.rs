//! The PLY header: format, elements and their properties, and where the body starts.

use crate::{Error, Place};
use std::path::Path;

/// How the body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// Whitespace-separated text.
    Ascii,
    /// Packed binary, little endian.
    BinaryLe,
    /// Packed binary, big endian.
    BinaryBe,
}

/// A scalar type of a property or a list's count and items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// The type named by a header word (the PLY 1.0 names and their sized aliases).
    pub(crate) fn from_word(word: &str) -> Option<Self> {
        Some(match word {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    /// Size in bytes in a binary body.
    pub(crate) fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    /// Whether the type is an integer type.
    pub(crate) fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

/// The shape of a property.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// One value.
    Scalar(Scalar),
    /// A count, then that many items.
    List {
        /// The count's type.
        count: Scalar,
        /// The items' type.
        item: Scalar,
    },
}

/// One `property` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Property {
    /// The property's name.
    pub name: String,
    /// Scalar or list, and the types.
    pub kind: Kind,
}

/// One `element` line and the properties that follow it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Element {
    /// The element's name (`vertex`, `face`, `range_grid`, ...).
    pub name: String,
    /// How many there are.
    pub count: u64,
    /// The properties, in body order.
    pub properties: Vec<Property>,
    /// The 1-based header line that declared the element.
    pub line: usize,
}

impl Element {
    /// The size of one element in a binary body when it has no list property.
    pub(crate) fn fixed_size(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => Some(s.size()),
                Kind::List { .. } => None,
            })
            .sum()
    }

    /// The fewest bytes one element can take in the body (every list empty; for text, one
    /// character per value).
    pub(crate) fn min_size(&self, encoding: Encoding) -> usize {
        match encoding {
            Encoding::Ascii => self.properties.len(),
            Encoding::BinaryLe | Encoding::BinaryBe => self
                .properties
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size(),
                    Kind::List { count, .. } => count.size(),
                })
                .sum(),
        }
    }

    /// The index of the property called `name`.
    pub(crate) fn find(&self, names: &[&str]) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| names.iter().any(|n| p.name.eq_ignore_ascii_case(n)))
    }
}

/// A parsed header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Header {
    /// The body's encoding.
    pub encoding: Encoding,
    /// The elements, in body order.
    pub elements: Vec<Element>,
    /// Byte offset of the first body byte (just after the `end_header` line).
    pub body_start: usize,
    /// The 1-based line number of the first body line (for text bodies).
    pub body_line: usize,
}

/// Shows at most 40 characters of a header word or line in a message.
fn shown(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if out.len() < s.len() {
        out.push_str("...");
    }
    out
}

/// Parses the header of `data` and checks every element count against the bytes after it.
///
/// # Errors
/// [`Error::Parse`] at the header line that is wrong (`Place::Line`).
pub(crate) fn parse(path: &Path, data: &[u8]) -> Result<Header, Error> {
    parse_head(path, data, data.len())
}

/// [`parse`] on the first bytes of a file of `file_len` bytes (`data` holds at least the header):
/// the counts are checked against the file's length, not against `data`.
pub(crate) fn parse_head(path: &Path, data: &[u8], file_len: usize) -> Result<Header, Error> {
    let err = |line: usize, msg: String| Error::parse(path, Place::Line(line), msg);
    if data.is_empty() {
        return Err(err(
            1,
            "empty file, expected a PLY header starting with 'ply'".into(),
        ));
    }
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= data.len() {
            return Err(err(
                line_no,
                "the header has no end_header line (the file ends inside the header)".into(),
            ));
        }
        line_no += 1;
        let rest = &data[pos..];
        let (raw, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], pos + i + 1),
            None => (rest, data.len()),
        };
        pos = next;
        let text = String::from_utf8_lossy(raw);
        let text = text.trim_end_matches('\r');
        let mut words = text.split_ascii_whitespace();
        let Some(keyword) = words.next() else {
            if line_no == 1 {
                return Err(err(
                    1,
                    "not a PLY file: the first line must be 'ply'".into(),
                ));
            }
            continue;
        };
        if line_no == 1 {
            if keyword != "ply" || words.next().is_some() {
                return Err(err(
                    1,
                    format!(
                        "not a PLY file: the first line must be 'ply', found '{}'",
                        shown(text)
                    ),
                ));
            }
            continue;
        }
        match keyword {
            "comment" | "obj_info" => {}
            "format" => {
                let word = words.next().unwrap_or("");
                encoding = Some(match word {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    _ => {
                        return Err(err(
                            line_no,
                            format!(
                                "unknown format '{}' (expected ascii, binary_little_endian or binary_big_endian)",
                                shown(word)
                            ),
                        ));
                    }
                });
                match words.next() {
                    Some("1.0" | "1") => {}
                    other => {
                        return Err(err(
                            line_no,
                            format!(
                                "unsupported PLY version '{}' (expected 1.0)",
                                shown(other.unwrap_or(""))
                            ),
                        ));
                    }
                }
            }
            "element" => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next())
                else {
                    return Err(err(
                        line_no,
                        format!("expected 'element NAME COUNT', found '{}'", shown(text)),
                    ));
                };
                let count: u64 = count.parse().map_err(|_| {
                    err(
                        line_no,
                        format!("element {} has a bad count '{}'", shown(name), shown(count)),
                    )
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(err(
                        line_no,
                        "a property line before any element line".into(),
                    ));
                };
                let words: Vec<&str> = words.collect();
                let ty = |w: &str| {
                    Scalar::from_word(w).ok_or_else(|| {
                        err(
                            line_no,
                            format!(
                                "unknown property type '{}' (expected char, uchar, short, ushort, int, uint, float, double or int8 .. float64)",
                                shown(w)
                            ),
                        )
                    })
                };
                let (kind, name) = match words.as_slice() {
                    ["list", count, item, name] => (
                        Kind::List {
                            count: ty(count)?,
                            item: ty(item)?,
                        },
                        name,
                    ),
                    [t, name] if *t != "list" => (Kind::Scalar(ty(t)?), name),
                    _ => {
                        return Err(err(
                            line_no,
                            format!(
                                "expected 'property TYPE NAME' or 'property list COUNT_TYPE ITEM_TYPE NAME', found '{}'",
                                shown(text)
                            ),
                        ));
                    }
                };
                if let Kind::List { count, .. } = kind
                    && !count.is_integer()
                {
                    return Err(err(
                        line_no,
                        format!("list {name} has a non-integer count type"),
                    ));
                }
                element.properties.push(Property {
                    name: (*name).to_string(),
                    kind,
                });
            }
            "end_header" => break,
            _ => {
                return Err(err(
                    line_no,
                    format!(
                        "expected a header line (format, element, property, comment, obj_info or end_header), found '{}'",
                        shown(text)
                    ),
                ));
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(err(2, "the header has no format line".into()));
    };
    let header = Header {
        encoding,
        elements,
        body_start: pos,
        body_line: line_no + 1,
    };
    check_counts(path, &header, file_len.max(data.len()))?;
    Ok(header)
}

/// Fails when the declared elements cannot fit in the bytes after the header, before anything
/// is allocated for them (a count of 2^40 is an error here, not an allocation).
fn check_counts(path: &Path, header: &Header, file_len: usize) -> Result<(), Error> {
    let left = (file_len - header.body_start) as u64;
    let mut needed: u64 = 0;
    for e in &header.elements {
        let min = e.min_size(header.encoding) as u64;
        let this = e.count.saturating_mul(min);
        if this > left {
            return Err(Error::parse(
                path,
                Place::Line(e.line),
                format!(
                    "element {} declares {} elements of at least {} bytes each, but only {} bytes follow the header (the file is truncated or the count is wrong)",
                    e.name, e.count, min, left
                ),
            ));
        }
        needed = needed.saturating_add(this);
        if needed > left {
            return Err(Error::parse(
                path,
                Place::Line(e.line),
                format!(
                    "the elements up to {} need at least {} bytes, but only {} bytes follow the header",
                    e.name, needed, left
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<Header, Error> {
        parse(Path::new("t.ply"), s.as_bytes())
    }

    fn line_of(e: Error) -> usize {
        match e {
            Error::Parse {
                place: Place::Line(n),
                ..
            } => n,
            other => panic!("expected a header error, got {other:?}"),
        }
    }

    #[test]
    fn parses_elements_lists_and_aliases() {
        let h = parse_str(
            "ply\r\nformat binary_big_endian 1.0\r\ncomment hi\r\nobj_info x\r\nelement vertex 2\r\n\
             property float32 x\r\nproperty double y\r\nproperty uint8 red\r\nelement face 1\r\n\
             property list uint8 int32 vertex_indices\r\nend_header\r\n0123456789012345678901234567890123456789",
        )
        .unwrap();
        assert_eq!(h.encoding, Encoding::BinaryBe);
        assert_eq!(h.elements.len(), 2);
        assert_eq!(h.elements[0].fixed_size(), Some(13));
        assert_eq!(h.elements[1].fixed_size(), None);
        assert_eq!(h.elements[1].min_size(Encoding::BinaryBe), 1);
        assert_eq!(h.elements[1].line, 9);
        assert_eq!(
            h.elements[1].properties[0].kind,
            Kind::List {
                count: Scalar::U8,
                item: Scalar::I32
            }
        );
        let text = "ply\r\nformat binary_big_endian 1.0\r\ncomment hi\r\nobj_info x\r\nelement vertex 2\r\n\
             property float32 x\r\nproperty double y\r\nproperty uint8 red\r\nelement face 1\r\n\
             property list uint8 int32 vertex_indices\r\nend_header\r\n";
        assert_eq!(h.body_start, text.len());
    }

    #[test]
    fn header_errors_name_the_line() {
        assert_eq!(line_of(parse_str("").unwrap_err()), 1);
        assert_eq!(line_of(parse_str("plx\n").unwrap_err()), 1);
        assert_eq!(
            line_of(parse_str("ply\nformat binary_middle_endian 1.0\nend_header\n").unwrap_err()),
            2
        );
        assert_eq!(
            line_of(parse_str("ply\nformat ascii 2.0\nend_header\n").unwrap_err()),
            2
        );
        let e = parse_str(
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float33 x\nend_header\n1\n",
        )
        .unwrap_err();
        assert!(e.to_string().contains("float33"), "{e}");
        assert_eq!(line_of(e), 4);
        assert_eq!(
            line_of(
                parse_str("ply\nformat ascii 1.0\nproperty float x\nend_header\n").unwrap_err()
            ),
            3
        );
        assert_eq!(
            line_of(
                parse_str("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
                    .unwrap_err()
            ),
            4
        );
        assert_eq!(
            line_of(parse_str("ply\nelement vertex 0\nend_header\n").unwrap_err()),
            2
        );
        assert_eq!(
            line_of(
                parse_str("ply\nformat ascii 1.0\nelement vertex x\nend_header\n").unwrap_err()
            ),
            3
        );
        assert_eq!(
            line_of(parse_str("ply\nformat ascii 1.0\nbogus\nend_header\n").unwrap_err()),
            3
        );
    }

    #[test]
    fn huge_counts_fail_before_allocating() {
        let e = parse_str(
            "ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\nproperty float x\nend_header\n\0\0\0\0",
        )
        .unwrap_err();
        assert!(e.to_string().contains("1099511627776"), "{e}");
        assert_eq!(line_of(e), 3);
        let e = parse_str(&format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nend_header\n1\n",
            u64::MAX
        ))
        .unwrap_err();
        assert_eq!(line_of(e), 3);
        // Two elements that fit alone but not together.
        let e = parse_str(
            "ply\nformat binary_little_endian 1.0\nelement a 1\nproperty float x\nelement b 1\nproperty float x\nend_header\n12345",
        )
        .unwrap_err();
        assert_eq!(line_of(e), 5);
    }
}
