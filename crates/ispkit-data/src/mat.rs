//! MATLAB MAT-files of version 5 and 7 (the Level 5 format that MATLAB's
//! `save` writes by default, compressed since version 7), read as a
//! [`Table`] and written from one.
//!
//! A log is a set of numeric vectors of one length: every real numeric
//! variable that is a row or column vector (double, single or any integer
//! class, stored in any numeric type, compressed or not) becomes a column of
//! that name. Vectors of another length than the log's (the longest ones),
//! matrices, complex, sparse, character, cell, struct and object variables
//! are left out, and asking for one of them names it and says why
//! ([`TableError::MatVariable`]). Version 7.3 files are HDF5 containers,
//! which this reader does not read: they are refused with the advice to save
//! with `-v7` ([`TableError::MatVersion`]).
//!
//! The format is MathWorks' "MAT-File Format" (Level 5): a 128-byte header
//! (text, subsystem offset, version `0x0100`, endian indicator `IM`), then
//! data elements, each an 8-byte tag (type, byte count; or the 4-byte small
//! form, count in the upper half) and its data padded to 8 bytes;
//! `miCOMPRESSED` elements hold one zlib-compressed element.

use std::io::{Read, Write};
use std::path::Path;

use crate::table::{Table, TableError};

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

impl Table {
    /// Reads a log by its extension: a MATLAB MAT-file (`.mat`, version
    /// 5/7; see [`crate::mat`]) or CSV (anything else).
    pub fn read_any(path: &Path) -> Result<Self, TableError> {
        let is_mat = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mat"));
        if is_mat {
            read_mat(path)
        } else {
            Self::read_csv(path)
        }
    }
}

/// Array classes (the low byte of the array flags).
fn class_name(class: u8) -> &'static str {
    match class {
        1 => "cell array",
        2 => "struct",
        3 => "object",
        4 => "character array",
        5 => "sparse matrix",
        6 => "double",
        7 => "single",
        8 => "int8",
        9 => "uint8",
        10 => "int16",
        11 => "uint16",
        12 => "int32",
        13 => "uint32",
        14 => "int64",
        15 => "uint64",
        _ => "unknown class",
    }
}

/// Whether a class is numeric (double, single, integers).
fn is_numeric(class: u8) -> bool {
    (6..=15).contains(&class)
}

/// A byte reader of one endianness over a buffer.
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    big: bool,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.buf.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }

    fn u32(&mut self) -> Option<u32> {
        let b: [u8; 4] = self.take(4)?.try_into().ok()?;
        Some(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    /// The next element's tag, data and the cursor after its padding.
    fn element(&mut self) -> Option<(u32, &'a [u8])> {
        let first = self.u32()?;
        if first >> 16 != 0 {
            // Small data element: count in the upper half, data in 4 bytes.
            let n = (first >> 16) as usize;
            let data = self.take(4)?;
            return Some((first & 0xffff, data.get(..n)?));
        }
        let n = self.u32()? as usize;
        let data = self.take(n)?;
        if first != MI_COMPRESSED {
            let pad = (8 - n % 8) % 8;
            // The last element of a stream may end without its padding.
            let pad = pad.min(self.buf.len() - self.pos);
            self.take(pad)?;
        }
        Some((first, data))
    }
}

/// Numbers of storage type `ty` as `f64`.
fn numbers(ty: u32, data: &[u8], big: bool) -> Option<Vec<f64>> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            data.chunks_exact($n)
                .map(|c| {
                    let b = c.try_into().ok()?;
                    Some(if big {
                        <$t>::from_be_bytes(b)
                    } else {
                        <$t>::from_le_bytes(b)
                    } as f64)
                })
                .collect()
        };
    }
    match ty {
        MI_INT8 => conv!(i8, 1),
        MI_UINT8 => conv!(u8, 1),
        MI_INT16 => conv!(i16, 2),
        MI_UINT16 => conv!(u16, 2),
        MI_INT32 => conv!(i32, 4),
        MI_UINT32 => conv!(u32, 4),
        MI_SINGLE => data
            .chunks_exact(4)
            .map(|c| {
                let b = c.try_into().ok()?;
                Some(f64::from(if big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                }))
            })
            .collect(),
        MI_DOUBLE => conv!(f64, 8),
        MI_INT64 => conv!(i64, 8),
        MI_UINT64 => conv!(u64, 8),
        _ => None,
    }
}

/// One variable: its name, and its vector or why it is not one.
type Variable = (String, Result<Vec<f64>, String>);

/// Parses a `miMATRIX` element's data.
fn matrix(data: &[u8], big: bool) -> Result<Variable, String> {
    let mut c = Cursor {
        buf: data,
        pos: 0,
        big,
    };
    let bad = || "a malformed array element".to_owned();
    let (_, flags) = c.element().ok_or_else(bad)?;
    let word = Cursor {
        buf: flags,
        pos: 0,
        big,
    }
    .u32()
    .ok_or_else(bad)?;
    let class = (word & 0xff) as u8;
    let complex = word & 0x0800 != 0;
    let (_, dims) = c.element().ok_or_else(bad)?;
    let dims: Vec<usize> = dims
        .chunks_exact(4)
        .map(|d| {
            let b = [d[0], d[1], d[2], d[3]];
            (if big {
                i32::from_be_bytes(b)
            } else {
                i32::from_le_bytes(b)
            })
            .max(0) as usize
        })
        .collect();
    let (_, name) = c.element().ok_or_else(bad)?;
    let name = String::from_utf8_lossy(name).into_owned();
    let shape = dims
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join("x");
    let what = class_name(class);
    if !is_numeric(class) {
        return Ok((
            name,
            Err(format!("a {what} ({shape}), not a numeric vector")),
        ));
    }
    if complex {
        return Ok((name, Err(format!("a complex {what} array ({shape})"))));
    }
    if dims.iter().filter(|d| **d > 1).count() > 1 {
        return Ok((
            name,
            Err(format!(
                "a {shape} {what} matrix, not a row or column vector"
            )),
        ));
    }
    // A vector: at most one dimension above 1, so the product is that one
    // (or 0), and cannot overflow.
    let len: usize = if dims.contains(&0) {
        0
    } else {
        dims.iter().copied().max().unwrap_or(0)
    };
    let (ty, real) = c.element().ok_or_else(bad)?;
    let v = numbers(ty, real, big)
        .ok_or_else(|| format!("variable `{name}`: unknown storage type {ty}"))?;
    if v.len() != len {
        return Err(format!(
            "variable `{name}`: {} numbers stored for a {shape} array",
            v.len()
        ));
    }
    Ok((name, Ok(v)))
}

/// The element compressed in `data`, inflated no further than the byte
/// count its own tag declares (and its padding): a compressed element that
/// inflates past what it says it holds is cut there, not read to the end
/// of memory.
fn inflate(data: &[u8], big: bool) -> std::io::Result<Vec<u8>> {
    let mut z = flate2::read::ZlibDecoder::new(data);
    let mut tag = [0u8; 8];
    z.read_exact(&mut tag)?;
    let word = |b: [u8; 4]| {
        if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        }
    };
    let first = word([tag[0], tag[1], tag[2], tag[3]]);
    // The small form holds its count in the upper half of the first word
    // and its data in the tag itself.
    let declared = if first >> 16 != 0 {
        0
    } else {
        u64::from(word([tag[4], tag[5], tag[6], tag[7]]))
    };
    let mut out = tag.to_vec();
    z.take(declared.div_ceil(8) * 8).read_to_end(&mut out)?;
    Ok(out)
}

/// Reads the variables of a Level 5 MAT-file held in `bytes`; `file` names it in errors.
fn variables(bytes: &[u8], file: &Path) -> Result<Vec<Variable>, TableError> {
    let bad = |message: String| TableError::Mat {
        file: file.to_owned(),
        message,
    };
    if bytes.len() < 128 {
        return Err(bad(
            "shorter than the 128-byte header of a MATLAB version 5/7 MAT-file".to_owned(),
        ));
    }
    let text = String::from_utf8_lossy(&bytes[..116]);
    if text.starts_with("MATLAB 7.3") || bytes.get(512..520) == Some(b"\x89HDF\r\n\x1a\n") {
        return Err(TableError::MatVersion {
            file: file.to_owned(),
        });
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => {
            return Err(bad(
                "no MATLAB version 5/7 header (version 4 files and other formats are not read; save with -v7)".to_owned(),
            ));
        }
    };
    let mut c = Cursor {
        buf: bytes,
        pos: 128,
        big,
    };
    let mut out = Vec::new();
    while c.pos + 8 <= bytes.len() {
        let at = c.pos;
        let (ty, data) = c
            .element()
            .ok_or_else(|| bad(format!("a data element at byte {at} runs past the end")))?;
        let inflated;
        let (ty, data) = if ty == MI_COMPRESSED {
            inflated = inflate(data, big)
                .map_err(|e| bad(format!("the compressed element at byte {at}: {e}")))?;
            let mut inner = Cursor {
                buf: &inflated,
                pos: 0,
                big,
            };
            inner
                .element()
                .ok_or_else(|| bad(format!("the compressed element at byte {at} is truncated")))?
        } else {
            (ty, data)
        };
        if ty == MI_MATRIX {
            if data.is_empty() {
                continue;
            }
            out.push(matrix(data, big).map_err(|m| bad(format!("at byte {at}: {m}")))?);
        }
    }
    Ok(out)
}

/// Reads a MAT-file (version 5/7) as a table; see the module docs.
pub fn read_mat(path: &Path) -> Result<Table, TableError> {
    let bytes = crate::file::read_bytes(path).map_err(|source| TableError::Io {
        file: path.to_owned(),
        source,
    })?;
    from_bytes(&bytes, path)
}

/// Reads MAT-file bytes as a table; `name` is used in messages.
pub fn from_bytes(bytes: &[u8], name: &Path) -> Result<Table, TableError> {
    let vars = variables(bytes, name)?;
    let n = vars
        .iter()
        .filter_map(|(_, v)| v.as_ref().ok().map(Vec::len))
        .filter(|l| *l > 1)
        .max()
        .unwrap_or(0);
    let mut names = Vec::new();
    let mut columns = Vec::new();
    let mut skipped = Vec::new();
    for (var, v) in vars {
        match v {
            Ok(v) if v.len() == n => {
                names.push(var);
                columns.push(v);
            }
            Ok(v) => {
                skipped.push((
                    var,
                    format!("{} samples, the log's vectors have {n}", v.len()),
                ));
            }
            Err(why) => skipped.push((var, why)),
        }
    }
    if names.is_empty() {
        return Err(TableError::Mat {
            file: name.to_owned(),
            message: if skipped.is_empty() {
                "no variables".to_owned()
            } else {
                format!(
                    "no numeric vector with more than one sample (found: {})",
                    skipped
                        .iter()
                        .map(|(v, why)| format!("`{v}`, {why}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            },
        });
    }
    Ok(Table::from_parts(names, columns, name.to_owned(), skipped))
}

/// Writes `table` as a MAT-file of version 5 (uncompressed) or 7 (each
/// variable compressed): one double column vector per column.
pub fn write_mat<W: Write>(table: &Table, mut out: W, compressed: bool) -> std::io::Result<()> {
    let mut header = [b' '; 128];
    let text = b"MATLAB 5.0 MAT-file, written by ispkit";
    header[..text.len()].copy_from_slice(text);
    header[116..124].fill(0);
    header[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
    header[126..128].copy_from_slice(b"IM");
    out.write_all(&header)?;
    for name in table.names() {
        let col = table.column(name).map_err(std::io::Error::other)?;
        fits(name, col.len())?;
        let el = matrix_element(name, col);
        if compressed {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(&el)?;
            let z = z.finish()?;
            out.write_all(&MI_COMPRESSED.to_le_bytes())?;
            out.write_all(
                &u32::try_from(z.len())
                    .map_err(std::io::Error::other)?
                    .to_le_bytes(),
            )?;
            out.write_all(&z)?;
        } else {
            out.write_all(&el)?;
        }
    }
    out.flush()
}

/// The most samples of a column a MAT-file of version 5/7 holds (with a
/// name of up to 8 bytes; a longer name takes its room): the byte count of
/// its matrix element is a 32-bit number, and holds 8 bytes a sample and
/// 48 of tags, flags and dimensions besides the padded name.
pub const MAX_MAT_SAMPLES: usize = (u32::MAX as usize - 48 - 8) / 8;

/// Refuses a column `name` of `len` samples that the format cannot hold
/// (its lengths would be cut to 32 bits).
fn fits(name: &str, len: usize) -> std::io::Result<()> {
    let body = len
        .checked_mul(8)
        .and_then(|d| d.checked_add(48 + name.len().div_ceil(8) * 8));
    if body.is_none_or(|b| b > u32::MAX as usize) || i32::try_from(len).is_err() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "column `{name}` of {len} samples: a MAT-file of version 5/7 holds at most {MAX_MAT_SAMPLES} samples per column (its lengths are 32-bit numbers); write CSV instead"
            ),
        ));
    }
    Ok(())
}

/// A tagged, padded element.
fn tagged(ty: u32, data: &[u8], out: &mut Vec<u8>) {
    out.extend_from_slice(&ty.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len() + (8 - data.len() % 8) % 8, 0);
}

/// A `miMATRIX` element of a double column vector.
fn matrix_element(name: &str, v: &[f64]) -> Vec<u8> {
    let mut body = Vec::new();
    let mut flags = 6u32.to_le_bytes().to_vec();
    flags.extend_from_slice(&0u32.to_le_bytes());
    tagged(MI_UINT32, &flags, &mut body);
    let mut dims = (v.len() as i32).to_le_bytes().to_vec();
    dims.extend_from_slice(&1i32.to_le_bytes());
    tagged(MI_INT32, &dims, &mut body);
    tagged(MI_INT8, name.as_bytes(), &mut body);
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    tagged(MI_DOUBLE, &data, &mut body);
    let mut el = Vec::new();
    tagged(MI_MATRIX, &body, &mut el);
    el
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-assembled big-endian file (independent of [`write_mat`]): a
    /// single row vector `y` = [1.5, -2, 3] stored as `miSINGLE`, its name in
    /// the small element form, a 2x2 double matrix `m`, and a char `c`.
    fn handmade() -> Vec<u8> {
        let mut f = vec![b' '; 116];
        f[..10].copy_from_slice(b"MATLAB 5.0");
        f.extend_from_slice(&[0; 8]);
        f.extend_from_slice(&0x0100u16.to_be_bytes());
        f.extend_from_slice(b"MI");
        let be = |v: u32| v.to_be_bytes();
        // y: flags (single = 7), dims 1x3, small-element name, 3 singles.
        let mut y = Vec::new();
        y.extend_from_slice(&be(MI_UINT32));
        y.extend_from_slice(&be(8));
        y.extend_from_slice(&be(7));
        y.extend_from_slice(&be(0));
        y.extend_from_slice(&be(MI_INT32));
        y.extend_from_slice(&be(8));
        y.extend_from_slice(&1i32.to_be_bytes());
        y.extend_from_slice(&3i32.to_be_bytes());
        y.extend_from_slice(&be((1 << 16) | MI_INT8));
        y.extend_from_slice(b"y\0\0\0");
        y.extend_from_slice(&be(MI_SINGLE));
        y.extend_from_slice(&be(12));
        for v in [1.5f32, -2.0, 3.0] {
            y.extend_from_slice(&v.to_be_bytes());
        }
        y.extend_from_slice(&[0; 4]);
        f.extend_from_slice(&be(MI_MATRIX));
        f.extend_from_slice(&be(y.len() as u32));
        f.extend_from_slice(&y);
        // m: a 2x2 double matrix; c: a char array.
        for (class, name, dims) in [(6u32, b'm', [2i32, 2]), (4, b'c', [1, 4])] {
            let mut m = Vec::new();
            m.extend_from_slice(&be(MI_UINT32));
            m.extend_from_slice(&be(8));
            m.extend_from_slice(&be(class));
            m.extend_from_slice(&be(0));
            m.extend_from_slice(&be(MI_INT32));
            m.extend_from_slice(&be(8));
            m.extend_from_slice(&dims[0].to_be_bytes());
            m.extend_from_slice(&dims[1].to_be_bytes());
            m.extend_from_slice(&be((1 << 16) | MI_INT8));
            m.extend_from_slice(&[name, 0, 0, 0]);
            m.extend_from_slice(&be(MI_DOUBLE));
            m.extend_from_slice(&be(32));
            m.extend_from_slice(&[0; 32]);
            f.extend_from_slice(&be(MI_MATRIX));
            f.extend_from_slice(&be(m.len() as u32));
            f.extend_from_slice(&m);
        }
        f
    }

    #[test]
    fn a_handmade_big_endian_single_row_vector_is_read() {
        let t = from_bytes(&handmade(), Path::new("h.mat")).unwrap();
        assert_eq!(t.names(), ["y"]);
        let y = t.column("y").unwrap();
        assert_eq!(y, [1.5, -2.0, 3.0]);
        // The matrix and the char array are named with the reason.
        let e = t.column("m").unwrap_err();
        assert!(
            matches!(&e, TableError::MatVariable { variable, reason, .. }
                if variable == "m" && reason.contains("2x2 double matrix")),
            "{e}"
        );
        let e = t.column("c").unwrap_err().to_string();
        assert!(e.contains("`c`") && e.contains("character array"), "{e}");
        // A name that is nowhere: the usual missing column.
        let e = t.column("zz").unwrap_err();
        assert!(matches!(e, TableError::MissingColumn { .. }), "{e}");
    }

    #[test]
    fn written_files_read_back_bit_for_bit_compressed_or_not() {
        let mut t = Table::with_columns(&["t", "u", "w"]);
        for k in 0..257 {
            let x = f64::from(k);
            t.push_row(&[x * 1e-3, (0.1 * x).sin() / 3.0, -x.sqrt() * 1e-7]);
        }
        for compressed in [false, true] {
            let mut buf = Vec::new();
            write_mat(&t, &mut buf, compressed).unwrap();
            let r = from_bytes(&buf, Path::new("x.mat")).unwrap();
            assert_eq!(r.names(), t.names());
            for n in t.names() {
                let (a, b) = (t.column(n).unwrap(), r.column(n).unwrap());
                assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
                assert_eq!(a.len(), b.len());
            }
            // Compression: the file holds miCOMPRESSED elements (type 15).
            let first_type = u32::from_le_bytes([buf[128], buf[129], buf[130], buf[131]]);
            assert_eq!(first_type, if compressed { 15 } else { 14 });
        }
    }

    #[test]
    fn shorter_vectors_are_left_out_and_named() {
        let mut a = Table::with_columns(&["u"]);
        let mut b = Table::with_columns(&["ts"]);
        for k in 0..10 {
            a.push_row(&[f64::from(k)]);
        }
        b.push_row(&[1e-3]);
        b.push_row(&[2e-3]);
        let mut buf = Vec::new();
        write_mat(&a, &mut buf, true).unwrap();
        let mut more = Vec::new();
        write_mat(&b, &mut more, false).unwrap();
        buf.extend_from_slice(&more[128..]);
        let t = from_bytes(&buf, Path::new("two.mat")).unwrap();
        assert_eq!(t.rows(), 10);
        let e = t.column("ts").unwrap_err().to_string();
        assert!(e.contains("2 samples, the log's vectors have 10"), "{e}");
    }

    #[test]
    fn columns_the_format_cannot_hold_are_refused_not_cut() {
        // 2^29 samples are 4 GiB of data: more than a 32-bit byte count.
        let e = fits("w", 1 << 29).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(
            e.to_string().contains("column `w` of 536870912 samples"),
            "{e}"
        );
        assert!(fits("w", 1 << 31).is_err());
        assert!(fits("w", MAX_MAT_SAMPLES).is_ok());
        assert!(fits("w", MAX_MAT_SAMPLES + 1).is_err());
        assert!(fits("a_longer_name", MAX_MAT_SAMPLES).is_err());
        // By hand: (2^32 - 1 - 48 - 8) / 8 = 536870904 (rounded down).
        assert_eq!(MAX_MAT_SAMPLES, 536_870_904);
    }

    #[test]
    fn dimensions_whose_product_overflows_are_a_matrix_not_a_panic() {
        // A 2^31-1 x 2^31-1 x 2^31-1 x 2^31-1 double: its product overflows
        // 64 bits; it is named a matrix.
        let mut f = vec![b' '; 128];
        f[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
        f[126..128].copy_from_slice(b"IM");
        let mut body = Vec::new();
        tagged(MI_UINT32, &[6, 0, 0, 0, 0, 0, 0, 0], &mut body);
        let dims: Vec<u8> = (0..4).flat_map(|_| i32::MAX.to_le_bytes()).collect();
        tagged(MI_INT32, &dims, &mut body);
        tagged(MI_INT8, b"m", &mut body);
        tagged(MI_DOUBLE, &1.0f64.to_le_bytes(), &mut body);
        tagged(MI_MATRIX, &body, &mut f);
        let v = variables(&f, Path::new("m.mat")).unwrap();
        assert_eq!(v[0].0, "m");
        let why = v[0].1.as_ref().unwrap_err();
        assert!(why.contains("matrix, not a row or column vector"), "{why}");
    }

    #[test]
    fn a_compressed_element_inflates_no_further_than_it_declares() {
        // An element that declares 8 bytes of data but whose stream goes on
        // with 1 MiB of zeros: inflated to its 16 bytes, not 1 MiB.
        let mut el = Vec::new();
        el.extend_from_slice(&MI_MATRIX.to_le_bytes());
        el.extend_from_slice(&8u32.to_le_bytes());
        el.extend_from_slice(&[0u8; 8]);
        el.extend(std::iter::repeat_n(0u8, 1 << 20));
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&el).unwrap();
        let z = z.finish().unwrap();
        assert!(z.len() < 4096);
        assert_eq!(inflate(&z, false).unwrap().len(), 16);
    }

    #[test]
    fn version_7_3_and_foreign_files_are_refused_with_advice() {
        let mut h = vec![b' '; 128];
        h[..19].copy_from_slice(b"MATLAB 7.3 MAT-file");
        let e = from_bytes(&h, Path::new("big.mat")).unwrap_err();
        assert!(matches!(e, TableError::MatVersion { .. }));
        assert!(e.to_string().contains("-v7"), "{e}");
        let e = from_bytes(b"t,u\n1,2\n", Path::new("x.mat")).unwrap_err();
        assert!(matches!(e, TableError::Mat { .. }), "{e}");
        let mut f = handmade();
        f.truncate(150);
        let e = from_bytes(&f, Path::new("cut.mat"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut.mat") && e.contains("past the end"), "{e}");
    }
}
