//! A reader for MATLAB v5 / v7 MAT files (not v7.3 / HDF5) returning a generic value tree:
//! numeric arrays with their dimensions, char arrays, structs with fields by name, cells.
//!
//! Covers what calibration and dataset files use: `miMATRIX` of the double, single and
//! integer classes (logical too; complex parts kept), char, struct and cell, inside
//! `miCOMPRESSED` elements or not, either byte order. Sparse arrays, objects and function
//! handles are kept as [`Value::Unsupported`] so that the rest of a file still reads.
//! Arrays are column-major, as MATLAB stores them; every number becomes an `f64` (64-bit
//! integers beyond 2^53 lose precision).

mod error;
mod numbers;
mod parse;

pub use error::MatError;

use std::path::Path;

/// One MATLAB array.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A numeric or logical array.
    Numeric(Numeric),
    /// A char array.
    Char(CharArray),
    /// A struct array.
    Struct(StructArray),
    /// A cell array.
    Cell(CellArray),
    /// An array of a class this reader does not decode (sparse, object, function handle...).
    Unsupported {
        /// The MATLAB class name.
        class: &'static str,
    },
}

/// The storage class of a numeric array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumericClass {
    /// `double`
    Double,
    /// `single`
    Single,
    /// `int8`
    Int8,
    /// `uint8` (also `logical`, see [`Numeric::logical`])
    UInt8,
    /// `int16`
    Int16,
    /// `uint16`
    UInt16,
    /// `int32`
    Int32,
    /// `uint32`
    UInt32,
    /// `int64`
    Int64,
    /// `uint64`
    UInt64,
}

/// A numeric array: `real[i + rows * j]` is element (i, j) (column-major).
#[derive(Clone, Debug, PartialEq)]
pub struct Numeric {
    /// MATLAB class of the array.
    pub class: NumericClass,
    /// True for a `logical` array.
    pub logical: bool,
    /// Dimensions, at least two (`[rows, cols, ...]`).
    pub dims: Vec<usize>,
    /// Real parts, column-major, `dims.iter().product()` of them.
    pub real: Vec<f64>,
    /// Imaginary parts for a complex array.
    pub imag: Option<Vec<f64>>,
}

/// A char array; `chars` is column-major like every MATLAB array.
#[derive(Clone, Debug, PartialEq)]
pub struct CharArray {
    /// Dimensions (`[1, n]` for a plain string).
    pub dims: Vec<usize>,
    /// The characters, column-major.
    pub chars: Vec<char>,
}

/// A struct array: `elements[i][f]` is field `field_names[f]` of element i (column-major).
#[derive(Clone, Debug, PartialEq)]
pub struct StructArray {
    /// Dimensions (`[1, 1]` for a scalar struct).
    pub dims: Vec<usize>,
    /// Field names, in file order (match by name, never by position).
    pub field_names: Vec<String>,
    /// One value per field for every element.
    pub elements: Vec<Vec<Value>>,
}

/// A cell array, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct CellArray {
    /// Dimensions.
    pub dims: Vec<usize>,
    /// The cells, column-major.
    pub cells: Vec<Value>,
}

/// The named top-level variables of a MAT file, in file order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MatFile {
    /// `(name, value)` pairs.
    pub variables: Vec<(String, Value)>,
}

impl MatFile {
    /// The variable with this name.
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.variables
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }

    /// The variable names, in file order.
    pub fn names(&self) -> Vec<&str> {
        self.variables.iter().map(|(n, _)| n.as_str()).collect()
    }
}

impl Value {
    /// The numeric array, if this is one.
    pub fn as_numeric(&self) -> Option<&Numeric> {
        match self {
            Value::Numeric(n) => Some(n),
            _ => None,
        }
    }

    /// The struct array, if this is one.
    pub fn as_struct(&self) -> Option<&StructArray> {
        match self {
            Value::Struct(s) => Some(s),
            _ => None,
        }
    }

    /// The cell array, if this is one.
    pub fn as_cell(&self) -> Option<&CellArray> {
        match self {
            Value::Cell(c) => Some(c),
            _ => None,
        }
    }

    /// The text of a char array, rows joined with newlines.
    pub fn as_string(&self) -> Option<String> {
        match self {
            Value::Char(c) => Some(c.text()),
            _ => None,
        }
    }

    /// A short description for error messages, such as `2x3 double` or `1x1 struct`.
    pub fn describe(&self) -> String {
        let dims = |d: &[usize]| {
            d.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("x")
        };
        match self {
            Value::Numeric(n) => format!("{} {:?}", dims(&n.dims), n.class).to_lowercase(),
            Value::Char(c) => format!("{} char", dims(&c.dims)),
            Value::Struct(s) => format!("{} struct", dims(&s.dims)),
            Value::Cell(c) => format!("{} cell", dims(&c.dims)),
            Value::Unsupported { class } => format!("{class} (not decoded)"),
        }
    }
}

impl Numeric {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.real.len()
    }

    /// True for an empty array.
    pub fn is_empty(&self) -> bool {
        self.real.is_empty()
    }

    /// Element (row, col) of a 2-D array.
    pub fn at(&self, row: usize, col: usize) -> Option<f64> {
        match self.dims[..] {
            [rows, cols] if row < rows && col < cols => self.real.get(row + rows * col).copied(),
            _ => None,
        }
    }
}

impl CharArray {
    /// The text: a row vector as one string, more rows joined with newlines.
    pub fn text(&self) -> String {
        let rows = self.dims.first().copied().unwrap_or(0);
        if rows <= 1 {
            return self.chars.iter().collect();
        }
        let cols = self.chars.len() / rows;
        (0..rows)
            .map(|r| {
                (0..cols)
                    .map(|c| self.chars[r + rows * c])
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl StructArray {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.elements.len()
    }

    /// True for an empty struct array.
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// Field `name` of element `index`.
    pub fn field_of(&self, index: usize, name: &str) -> Option<&Value> {
        let f = self.field_names.iter().position(|n| n == name)?;
        self.elements.get(index).and_then(|e| e.get(f))
    }

    /// Field `name` of a scalar (1x1) struct; `None` for other sizes.
    pub fn field(&self, name: &str) -> Option<&Value> {
        if self.elements.len() == 1 {
            self.field_of(0, name)
        } else {
            None
        }
    }
}

/// True when `bytes` start like a MAT file (`MATLAB` text header).
pub fn is_mat_file(bytes: &[u8]) -> bool {
    bytes.starts_with(b"MATLAB")
}

/// Reads a MAT file.
pub fn read(path: &Path) -> Result<MatFile, MatError> {
    let bytes = std::fs::read(path).map_err(|source| MatError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&bytes, path)
}

/// Parses the bytes of a MAT file; `path_for_errors` only labels errors.
pub fn parse(bytes: &[u8], path_for_errors: &Path) -> Result<MatFile, MatError> {
    parse::parse_file(bytes).map_err(|e| MatError::Format {
        path: path_for_errors.to_path_buf(),
        offset: e.offset,
        problem: e.problem,
        source: e.source,
    })
}
