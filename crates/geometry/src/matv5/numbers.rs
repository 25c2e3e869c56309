//! MAT v5 numeric data types: their codes, sizes, and decoding to f64 in either byte order.

use super::NumericClass;

pub(super) const MI_INT8: u32 = 1;
pub(super) const MI_UINT8: u32 = 2;
pub(super) const MI_INT16: u32 = 3;
pub(super) const MI_UINT16: u32 = 4;
pub(super) const MI_INT32: u32 = 5;
pub(super) const MI_UINT32: u32 = 6;
pub(super) const MI_SINGLE: u32 = 7;
pub(super) const MI_DOUBLE: u32 = 9;
pub(super) const MI_INT64: u32 = 12;
pub(super) const MI_UINT64: u32 = 13;

pub(super) fn numeric_class(class: u8) -> NumericClass {
    match class {
        6 => NumericClass::Double,
        7 => NumericClass::Single,
        8 => NumericClass::Int8,
        9 => NumericClass::UInt8,
        10 => NumericClass::Int16,
        11 => NumericClass::UInt16,
        12 => NumericClass::Int32,
        13 => NumericClass::UInt32,
        14 => NumericClass::Int64,
        _ => NumericClass::UInt64,
    }
}

/// Decodes a numeric data element of type `kind` into f64 (`None` for a non-numeric type).
pub(super) fn numbers(kind: u32, data: &[u8], big_endian: bool) -> Option<Vec<f64>> {
    macro_rules! decode {
        ($t:ty, $n:expr) => {
            data.chunks_exact($n)
                .map(|c| {
                    let b = c.try_into().unwrap_or([0; $n]);
                    (if big_endian {
                        <$t>::from_be_bytes(b)
                    } else {
                        <$t>::from_le_bytes(b)
                    }) as f64
                })
                .collect()
        };
    }
    if !data.len().is_multiple_of(element_size(kind)?) {
        return None;
    }
    Some(match kind {
        MI_INT8 => data.iter().map(|&b| b as i8 as f64).collect(),
        MI_UINT8 => data.iter().map(|&b| b as f64).collect(),
        MI_INT16 => decode!(i16, 2),
        MI_UINT16 => decode!(u16, 2),
        MI_INT32 => decode!(i32, 4),
        MI_UINT32 => decode!(u32, 4),
        MI_SINGLE => decode!(f32, 4),
        MI_DOUBLE => decode!(f64, 8),
        MI_INT64 => decode!(i64, 8),
        _ => decode!(u64, 8),
    })
}

fn element_size(kind: u32) -> Option<usize> {
    match kind {
        MI_INT8 | MI_UINT8 => Some(1),
        MI_INT16 | MI_UINT16 => Some(2),
        MI_INT32 | MI_UINT32 | MI_SINGLE => Some(4),
        MI_DOUBLE | MI_INT64 | MI_UINT64 => Some(8),
        _ => None,
    }
}
