//! NumPy's `.npy` array format (versions 1.0 to 3.0): C-order arrays of floats, integers,
//! booleans and fixed-width unicode strings. Writes little-endian version 1.0 headers.

const MAGIC: &[u8] = b"\x93NUMPY";

/// The elements of an array, flattened in C (row-major) order.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    /// `<f8` (`f4` read as well).
    Float(Vec<f64>),
    /// `<i8` (every signed and unsigned integer width read as well).
    Int(Vec<i64>),
    /// `|b1`.
    Bool(Vec<bool>),
    /// `<U{n}`: fixed-width UTF-32 strings.
    Str(Vec<String>),
}

impl NpyData {
    fn len(&self) -> usize {
        match self {
            NpyData::Float(v) => v.len(),
            NpyData::Int(v) => v.len(),
            NpyData::Bool(v) => v.len(),
            NpyData::Str(v) => v.len(),
        }
    }
}

/// An n-dimensional array.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// Dimensions; empty for a scalar.
    pub shape: Vec<usize>,
    /// `shape.iter().product()` elements in C order.
    pub data: NpyData,
}

impl NpyArray {
    /// An array of the given shape; `None` when the element count does not fill it.
    pub fn new(shape: Vec<usize>, data: NpyData) -> Option<NpyArray> {
        (shape.iter().product::<usize>() == data.len()).then_some(NpyArray { shape, data })
    }

    /// The elements as floats (integers and booleans converted); `None` for strings.
    pub fn to_f64(&self) -> Option<Vec<f64>> {
        match &self.data {
            NpyData::Float(v) => Some(v.clone()),
            NpyData::Int(v) => Some(v.iter().map(|&i| i as f64).collect()),
            NpyData::Bool(v) => Some(v.iter().map(|&b| f64::from(u8::from(b))).collect()),
            NpyData::Str(_) => None,
        }
    }

    /// The `.npy` file bytes (version 1.0, little-endian, C order).
    pub fn to_bytes(&self) -> Vec<u8> {
        let width = match &self.data {
            NpyData::Str(v) => v
                .iter()
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
                .max(1),
            _ => 0,
        };
        let descr = match &self.data {
            NpyData::Float(_) => "<f8".to_string(),
            NpyData::Int(_) => "<i8".to_string(),
            NpyData::Bool(_) => "|b1".to_string(),
            NpyData::Str(_) => format!("<U{width}"),
        };
        let shape = match self.shape.as_slice() {
            [] => "()".to_string(),
            [n] => format!("({n},)"),
            dims => format!(
                "({})",
                dims.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        // magic (6) + version (2) + length (2) + header, padded so the data is 64-byte aligned.
        let unpadded = MAGIC.len() + 4 + header.len() + 1;
        header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
        header.push('\n');
        let mut bytes = Vec::with_capacity(10 + header.len() + self.data.len() * 8);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&[1, 0]);
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        match &self.data {
            NpyData::Float(v) => v.iter().for_each(|x| bytes.extend(x.to_le_bytes())),
            NpyData::Int(v) => v.iter().for_each(|x| bytes.extend(x.to_le_bytes())),
            NpyData::Bool(v) => bytes.extend(v.iter().map(|&b| u8::from(b))),
            NpyData::Str(v) => {
                for s in v {
                    let mut chars: Vec<u32> = s.chars().map(u32::from).collect();
                    chars.resize(width, 0);
                    chars.iter().for_each(|c| bytes.extend(c.to_le_bytes()));
                }
            }
        }
        bytes
    }

    /// Parses `.npy` file bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<NpyArray, String> {
        if bytes.len() < 10 || &bytes[..6] != MAGIC {
            return Err("not a .npy array (bad magic string)".into());
        }
        let (header_len, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 if bytes.len() >= 12 => (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            ),
            v => return Err(format!("unsupported .npy version {v}")),
        };
        let header = bytes
            .get(start..start + header_len)
            .and_then(|h| std::str::from_utf8(h).ok())
            .ok_or("truncated or non-text .npy header")?;
        let descr = header_value(header, "descr")?;
        let descr = descr.trim_matches(|c| c == '\'' || c == '"');
        if header_value(header, "fortran_order")? != "False" {
            return Err("Fortran-order arrays are not supported; save with C order".into());
        }
        let shape = parse_shape(&header_value(header, "shape")?)?;
        let count: usize = shape.iter().product();
        let body = &bytes[start + header_len..];
        let data = decode(descr, body, count)?;
        Ok(NpyArray { shape, data })
    }
}

/// The text of `key`'s value in the header dictionary.
fn header_value(header: &str, key: &str) -> Result<String, String> {
    let missing = || format!(".npy header has no {key:?}: {header}");
    let at = header
        .find(&format!("'{key}'"))
        .or_else(|| header.find(&format!("\"{key}\"")))
        .ok_or_else(missing)?;
    let rest = header[at + key.len() + 2..].trim_start();
    let rest = rest.strip_prefix(':').ok_or_else(missing)?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')').map(|i| i + 1)
    } else if let Some(quote @ ('\'' | '"')) = rest.chars().next() {
        rest[1..].find(quote).map(|i| i + 2)
    } else {
        rest.find([',', '}'])
    };
    Ok(rest[..end.ok_or_else(missing)?].trim().to_string())
}

fn parse_shape(text: &str) -> Result<Vec<usize>, String> {
    text.trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.trim_end_matches('L')
                .parse()
                .map_err(|_| format!("bad .npy shape {text}"))
        })
        .collect()
}

/// Decodes `count` elements of NumPy dtype `descr` (e.g. `<f8`, `>i4`, `|b1`, `<U5`).
fn decode(descr: &str, body: &[u8], count: usize) -> Result<NpyData, String> {
    let unsupported = || format!("unsupported .npy dtype {descr:?}");
    let mut chars = descr.chars();
    let order = chars.next().ok_or_else(unsupported)?;
    let kind = chars.next().ok_or_else(unsupported)?;
    let size: usize = chars.as_str().parse().map_err(|_| unsupported())?;
    let big = match order {
        '<' | '|' | '=' => false,
        '>' => true,
        _ => return Err(unsupported()),
    };
    let item = if kind == 'U' { 4 * size } else { size };
    let needed = count * item;
    if body.len() < needed {
        return Err(format!(
            ".npy data is truncated: {} bytes for {count} elements of {descr}",
            body.len()
        ));
    }
    let words = body[..needed].chunks_exact(item.max(1));
    let bytes_of = |w: &[u8]| -> [u8; 8] {
        let mut b = [0u8; 8];
        if big {
            b[..w.len()].copy_from_slice(w);
            b[..w.len()].reverse();
        } else {
            b[..w.len()].copy_from_slice(w);
        }
        b
    };
    let sign_extend = |b: [u8; 8]| {
        let shift = 64 - 8 * size as u32;
        ((u64::from_le_bytes(b) << shift) as i64) >> shift
    };
    Ok(match (kind, size) {
        ('f', 8) => NpyData::Float(words.map(|w| f64::from_le_bytes(bytes_of(w))).collect()),
        ('f', 4) => NpyData::Float(
            words
                .map(|w| {
                    let b = bytes_of(w);
                    f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                })
                .collect(),
        ),
        ('i', 1 | 2 | 4 | 8) => NpyData::Int(words.map(|w| sign_extend(bytes_of(w))).collect()),
        ('u', 1 | 2 | 4) => NpyData::Int(
            words
                .map(|w| u64::from_le_bytes(bytes_of(w)) as i64)
                .collect(),
        ),
        ('u', 8) => NpyData::Int(
            words
                .map(|w| i64::try_from(u64::from_le_bytes(bytes_of(w))))
                .collect::<Result<_, _>>()
                .map_err(|_| "uint64 value too large".to_string())?,
        ),
        ('b', 1) => NpyData::Bool(body[..needed].iter().map(|&b| b != 0).collect()),
        ('U', _) => NpyData::Str(
            words
                .map(|w| {
                    w.chunks_exact(4)
                        .map(|c| {
                            let c: [u8; 4] = c.try_into().unwrap_or_default();
                            if big {
                                u32::from_be_bytes(c)
                            } else {
                                u32::from_le_bytes(c)
                            }
                        })
                        .take_while(|&c| c != 0)
                        .map(|c| char::from_u32(c).ok_or("invalid unicode in .npy string"))
                        .collect::<Result<String, _>>()
                })
                .collect::<Result<_, _>>()?,
        ),
        _ => return Err(unsupported()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_every_written_type() {
        let arrays = [
            NpyArray::new(
                vec![2, 3],
                NpyData::Float(vec![1.5, -2.0, f64::MAX, 0.0, 1e-300, 7.0]),
            ),
            NpyArray::new(vec![3], NpyData::Int(vec![-1, i64::MAX, 4])),
            NpyArray::new(vec![], NpyData::Int(vec![42])),
            NpyArray::new(vec![2, 1], NpyData::Bool(vec![true, false])),
            NpyArray::new(vec![2], NpyData::Str(vec!["kp00".into(), "µ-ß".into()])),
            NpyArray::new(vec![0, 3], NpyData::Float(vec![])),
        ];
        for array in arrays {
            let array = array.unwrap();
            let bytes = array.to_bytes();
            let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
            assert_eq!((10 + header_len) % 64, 0);
            assert_eq!(NpyArray::from_bytes(&bytes).unwrap(), array);
        }
    }

    #[test]
    fn reads_other_widths_and_byte_orders() {
        let header = |descr: &str, shape: &str, fortran: &str| {
            let h =
                format!("{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}\n");
            let mut b = b"\x93NUMPY\x01\x00".to_vec();
            b.extend((h.len() as u16).to_le_bytes());
            b.extend(h.as_bytes());
            b
        };
        let mut be = header(">i4", "(2,)", "False");
        be.extend((-3i32).to_be_bytes());
        be.extend(7i32.to_be_bytes());
        assert_eq!(
            NpyArray::from_bytes(&be).unwrap().data,
            NpyData::Int(vec![-3, 7])
        );
        let mut f4 = header("<f4", "(1,)", "False");
        f4.extend(0.5f32.to_le_bytes());
        assert_eq!(NpyArray::from_bytes(&f4).unwrap().to_f64(), Some(vec![0.5]));
        let mut short = header("<f8", "(2,)", "False");
        short.extend(1.0f64.to_le_bytes());
        assert!(NpyArray::from_bytes(&short)
            .unwrap_err()
            .contains("truncated"));
        assert!(NpyArray::from_bytes(b"not an array").is_err());
        let mut fortran = header("<f8", "(1,)", "True");
        fortran.extend(1.0f64.to_le_bytes());
        assert!(NpyArray::from_bytes(&fortran)
            .unwrap_err()
            .contains("Fortran"));
    }
}
