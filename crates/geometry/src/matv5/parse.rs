//! Byte-level parsing of MAT v5 data elements (MATLAB's "MAT-File Format", 2019 edition):
//! every read is bounds-checked, so truncated or corrupt files give errors, never panics.

mod arrays;

use super::numbers::{MI_INT32, MI_INT8, MI_UINT32, MI_UINT8};
use super::{MatFile, Numeric, NumericClass, Value};
use flate2::{Decompress, FlushDecompress, Status};

const HEADER_LEN: usize = 128;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
/// Nesting deeper than this (cells in structs in cells ...) is taken as a corrupt file.
const MAX_DEPTH: usize = 64;

/// A parse failure at a byte offset.
pub(super) struct ParseError {
    pub offset: usize,
    pub problem: String,
    /// The decompressor's error, for a corrupt compressed element.
    pub source: Option<flate2::DecompressError>,
}

type Result<T> = std::result::Result<T, ParseError>;

/// Parses a whole file: the 128-byte header, then the top-level data elements.
pub(super) fn parse_file(bytes: &[u8]) -> Result<MatFile> {
    let fail = |offset, problem: &str| ParseError {
        offset,
        problem: problem.to_string(),
        source: None,
    };
    if bytes.len() < HEADER_LEN {
        return Err(fail(
            bytes.len(),
            "truncated: shorter than the 128-byte MAT header",
        ));
    }
    let big_endian = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => return Err(fail(126, "not a MAT v5 file (no endian indicator)")),
    };
    let version = if big_endian {
        u16::from_be_bytes([bytes[124], bytes[125]])
    } else {
        u16::from_le_bytes([bytes[124], bytes[125]])
    };
    if version == 0x0200 {
        return Err(fail(
            124,
            "MATLAB v7.3 (HDF5) files are not supported: re-save with -v7",
        ));
    }
    if version != 0x0100 {
        return Err(fail(
            124,
            &format!("unknown MAT file version {version:#06x}"),
        ));
    }
    let mut reader = Reader::new(bytes, HEADER_LEN, Some(0), 0, big_endian);
    let mut file = MatFile::default();
    while reader.remaining() > 0 {
        if reader.remaining() < 8 && bytes[reader.pos..].iter().all(|&b| b == 0) {
            break;
        }
        let tag_offset = reader.offset();
        let element = reader.element()?;
        let parsed = match element.kind {
            MI_MATRIX => Some(reader.child(&element).matrix(0)?),
            MI_COMPRESSED => {
                let inflated = inflate(element.data).map_err(|(problem, source)| ParseError {
                    offset: tag_offset,
                    problem,
                    source,
                })?;
                let mut inner = Reader::new(&inflated, 0, None, tag_offset, big_endian);
                let matrix = inner.element()?;
                if matrix.kind != MI_MATRIX {
                    None
                } else {
                    Some(inner.child(&matrix).matrix(0)?)
                }
            }
            _ => None,
        };
        if let Some((name, value)) = parsed {
            file.variables.push((name, value));
        }
    }
    Ok(file)
}

/// Inflates a zlib stream, failing unless the stream ends properly (a truncated file); the
/// error says what is wrong, with the decompressor's error when it has one.
fn inflate(data: &[u8]) -> std::result::Result<Vec<u8>, (String, Option<flate2::DecompressError>)> {
    let mut decompress = Decompress::new(true);
    let mut out = Vec::with_capacity(data.len().saturating_mul(4).max(1024));
    loop {
        if out.len() == out.capacity() {
            out.reserve(out.capacity());
        }
        let (consumed, produced) = (decompress.total_in() as usize, out.len());
        let input = &data[consumed.min(data.len())..];
        let status = decompress
            .decompress_vec(input, &mut out, FlushDecompress::None)
            .map_err(|e| (format!("corrupt compressed element: {e}"), Some(e)))?;
        if status == Status::StreamEnd {
            return Ok(out);
        }
        let stalled = decompress.total_in() as usize == consumed && out.len() == produced;
        if stalled && out.len() < out.capacity() {
            return Err((
                "truncated compressed element (the file ends early)".into(),
                None,
            ));
        }
    }
}

/// One data element: its type and its payload.
struct Element<'a> {
    kind: u32,
    data: &'a [u8],
    /// Position of `data` in the buffer the element was read from.
    start: usize,
}

/// A cursor over a byte buffer. Errors are reported at a file offset: `base + pos` when the
/// buffer is a slice of the file, else `label` (the offset of the compressed element).
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    base: Option<usize>,
    label: usize,
    big_endian: bool,
}

/// The `i`-th 32-bit word of `bytes`.
fn word(bytes: &[u8], i: usize, big_endian: bool) -> Option<u32> {
    let b: [u8; 4] = bytes.get(4 * i..4 * i + 4)?.try_into().ok()?;
    Some(if big_endian {
        u32::from_be_bytes(b)
    } else {
        u32::from_le_bytes(b)
    })
}

impl<'a> Reader<'a> {
    /// A reader of a whole file (`base` Some(0)) or of a decompressed buffer (`base` None).
    fn new(
        bytes: &'a [u8],
        pos: usize,
        base: Option<usize>,
        label: usize,
        big_endian: bool,
    ) -> Reader<'a> {
        Reader {
            bytes,
            pos,
            base,
            label,
            big_endian,
        }
    }

    /// A reader over the payload of `element`, read from this reader's buffer.
    fn child(&self, element: &Element<'a>) -> Reader<'a> {
        Reader {
            bytes: element.data,
            pos: 0,
            base: self.base.map(|b| b + element.start),
            label: self.label,
            big_endian: self.big_endian,
        }
    }

    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn offset(&self) -> usize {
        self.base.map_or(self.label, |b| b + self.pos)
    }

    fn fail<T>(&self, problem: impl Into<String>) -> Result<T> {
        Err(ParseError {
            offset: self.offset(),
            problem: problem.into(),
            source: None,
        })
    }

    /// The next data element (small or normal format), skipping its padding.
    fn element(&mut self) -> Result<Element<'a>> {
        let tail = &self.bytes[self.pos..];
        let Some(first) = word(tail, 0, self.big_endian) else {
            return self.fail("truncated: a data element tag is cut off");
        };
        if first >> 16 != 0 {
            // Small element: type and size share the first word, data in the second.
            let (kind, n) = (first & 0xffff, (first >> 16) as usize);
            if n > 4 || tail.len() < 8 {
                return self.fail("truncated or corrupt small data element");
            }
            let start = self.pos + 4;
            self.pos += 8;
            return Ok(Element {
                kind,
                data: &self.bytes[start..start + n],
                start,
            });
        }
        let Some(n) = word(tail, 1, self.big_endian) else {
            return self.fail("truncated: a data element tag is cut off");
        };
        let start = self.pos + 8;
        let Some(data) = self.bytes.get(start..start.saturating_add(n as usize)) else {
            return self.fail(format!(
                "truncated: an element of {n} bytes but only {} left",
                self.bytes.len().saturating_sub(start)
            ));
        };
        let end = start + n as usize;
        self.pos = if first == MI_COMPRESSED {
            end
        } else {
            end.next_multiple_of(8).min(self.bytes.len())
        };
        Ok(Element {
            kind: first,
            data,
            start,
        })
    }

    /// The next element, which must be of one of the `kinds`.
    fn expect(&mut self, kinds: &[u32], what: &str) -> Result<Element<'a>> {
        let element = self.element()?;
        if !kinds.contains(&element.kind) {
            return self.fail(format!("expected {what}, found data type {}", element.kind));
        }
        Ok(element)
    }

    /// The body of a miMATRIX element: `(name, value)`.
    fn matrix(&mut self, depth: usize) -> Result<(String, Value)> {
        if depth > MAX_DEPTH {
            return self.fail("arrays nested too deeply");
        }
        if self.remaining() == 0 {
            // An empty miMATRIX stands for an empty array.
            let empty = empty_double();
            return Ok((String::new(), empty));
        }
        let flags = self.expect(&[MI_UINT32], "array flags")?;
        let flag_word = word(flags.data, 0, self.big_endian);
        let Some(flag_word) = flag_word.filter(|_| flags.data.len() == 8) else {
            return self.fail("array flags must be 8 bytes");
        };
        let class = (flag_word & 0xff) as u8;
        let (complex, logical) = (flag_word & 0x800 != 0, flag_word & 0x200 != 0);
        let dims_element = self.expect(&[MI_INT32], "dimensions")?;
        let dims = self.dims(dims_element.data)?;
        let name_element = self.expect(&[MI_INT8, MI_UINT8], "array name")?;
        let name = String::from_utf8_lossy(name_element.data).into_owned();
        let numel = dims
            .iter()
            .try_fold(1usize, |acc, &d| acc.checked_mul(d))
            .filter(|&n| n <= self.bytes.len().saturating_mul(8).max(1 << 20))
            .map_or_else(|| self.fail("dimensions too large for the file"), Ok)?;
        let value = match class {
            1 => self.cell(dims, numel, depth)?,
            2 => self.structure(dims, numel, depth)?,
            4 => self.char_array(dims, numel)?,
            6..=15 => self.numeric(class, dims, numel, complex, logical)?,
            3 => Value::Unsupported { class: "object" },
            5 => Value::Unsupported { class: "sparse" },
            16 => Value::Unsupported {
                class: "function_handle",
            },
            17 => Value::Unsupported { class: "opaque" },
            other => return self.fail(format!("unknown array class {other}")),
        };
        Ok((name, value))
    }

    fn dims(&self, data: &[u8]) -> Result<Vec<usize>> {
        if data.len() < 8 || !data.len().is_multiple_of(4) {
            return self.fail("an array needs at least two dimensions");
        }
        (0..data.len() / 4)
            .map(|i| match word(data, i, self.big_endian).map(|d| d as i32) {
                Some(d) if d >= 0 => Ok(d as usize),
                _ => self.fail("negative dimension"),
            })
            .collect()
    }

    /// The miMATRIX element that holds one cell or struct field.
    fn nested(&mut self, depth: usize) -> Result<Value> {
        let element = self.expect(&[MI_MATRIX], "a nested array")?;
        Ok(self.child(&element).matrix(depth + 1)?.1)
    }
}

fn empty_double() -> Value {
    Value::Numeric(Numeric {
        class: NumericClass::Double,
        logical: false,
        dims: vec![0, 0],
        real: Vec::new(),
        imag: None,
    })
}
