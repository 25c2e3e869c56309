//! The bodies of the array classes of a miMATRIX element (cell, struct, char, numeric),
//! read by the parent module's [`Reader`] once the flags, dimensions and name are known.

use super::{word, Reader, Result};
use crate::matv5::numbers::{numbers, numeric_class, MI_INT32, MI_INT8, MI_UINT16, MI_UINT8};
use crate::matv5::{CellArray, CharArray, Numeric, StructArray, Value};

const MI_UTF8: u32 = 16;
const MI_UTF16: u32 = 17;

impl<'a> Reader<'a> {
    /// A cell array: `numel` nested arrays.
    pub(super) fn cell(&mut self, dims: Vec<usize>, numel: usize, depth: usize) -> Result<Value> {
        let cells = (0..numel)
            .map(|_| self.nested(depth))
            .collect::<Result<Vec<_>>>()?;
        Ok(Value::Cell(CellArray { dims, cells }))
    }

    /// A struct array: the field names, then `numel` x fields nested arrays.
    pub(super) fn structure(
        &mut self,
        dims: Vec<usize>,
        numel: usize,
        depth: usize,
    ) -> Result<Value> {
        let length_element = self.expect(&[MI_INT32], "the field name length")?;
        let length = match word(length_element.data, 0, self.big_endian) {
            Some(l) if l > 0 => l as usize,
            _ => return self.fail("invalid struct field name length"),
        };
        let names_element = self.expect(&[MI_INT8, MI_UINT8], "struct field names")?;
        if !names_element.data.len().is_multiple_of(length) {
            return self.fail("struct field names do not fill whole slots");
        }
        let field_names: Vec<String> = names_element
            .data
            .chunks(length)
            .map(|chunk| {
                let end = chunk.iter().position(|&b| b == 0).unwrap_or(chunk.len());
                String::from_utf8_lossy(&chunk[..end]).into_owned()
            })
            .collect();
        let elements = (0..numel)
            .map(|_| {
                (0..field_names.len())
                    .map(|_| self.nested(depth))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Value::Struct(StructArray {
            dims,
            field_names,
            elements,
        }))
    }

    /// A char array of `numel` characters (UTF-8, UTF-16 or 8-bit data).
    pub(super) fn char_array(&mut self, dims: Vec<usize>, numel: usize) -> Result<Value> {
        if numel == 0 && self.remaining() == 0 {
            return Ok(Value::Char(CharArray {
                dims,
                chars: Vec::new(),
            }));
        }
        let data = self.element()?;
        let chars: Vec<char> = match data.kind {
            MI_UTF8 => String::from_utf8_lossy(data.data).chars().collect(),
            MI_UINT16 | MI_UTF16 => {
                let units: Vec<u16> = data
                    .data
                    .chunks_exact(2)
                    .map(|b| {
                        if self.big_endian {
                            u16::from_be_bytes([b[0], b[1]])
                        } else {
                            u16::from_le_bytes([b[0], b[1]])
                        }
                    })
                    .collect();
                char::decode_utf16(units)
                    .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
                    .collect()
            }
            MI_UINT8 | MI_INT8 => data.data.iter().map(|&b| b as char).collect(),
            other => return self.fail(format!("char data of unsupported type {other}")),
        };
        if chars.len() != numel {
            return self.fail(format!(
                "char array of {numel} elements holds {}",
                chars.len()
            ));
        }
        Ok(Value::Char(CharArray { dims, chars }))
    }

    /// A numeric array of `numel` numbers (and as many imaginary parts when `complex`).
    pub(super) fn numeric(
        &mut self,
        class: u8,
        dims: Vec<usize>,
        numel: usize,
        complex: bool,
        logical: bool,
    ) -> Result<Value> {
        let part = |reader: &mut Reader<'a>| -> Result<Vec<f64>> {
            let element = reader.element()?;
            let values = numbers(element.kind, element.data, reader.big_endian).map_or_else(
                || reader.fail(format!("numeric data of unsupported type {}", element.kind)),
                Ok,
            )?;
            if values.len() != numel {
                return reader.fail(format!(
                    "array of {numel} elements holds {} numbers",
                    values.len()
                ));
            }
            Ok(values)
        };
        let real = if numel == 0 && self.remaining() == 0 {
            Vec::new()
        } else {
            part(self)?
        };
        let imag = if complex { Some(part(self)?) } else { None };
        Ok(Value::Numeric(Numeric {
            class: numeric_class(class),
            logical,
            dims,
            real,
            imag,
        }))
    }
}
