//! A minimal MATLAB v5 (Level 5 MAT-file) writer for fixtures: uncompressed, little-endian,
//! double arrays and scalar structs, exactly as MATLAB's `save -v6` lays them out.

use std::path::Path;

const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_STRUCT: u32 = 2;
const MX_DOUBLE: u32 = 6;
const FIELD_NAME_LENGTH: usize = 32;

/// A value to write.
pub enum MatValue {
    /// A double array; `data` column-major, `dims.iter().product()` long.
    Double { dims: Vec<usize>, data: Vec<f64> },
    /// A 1x1 struct with fields in this order.
    Struct(Vec<(String, MatValue)>),
}

impl MatValue {
    /// A `rows x cols` double matrix from row-major rows.
    pub fn matrix(rows: &[Vec<f64>]) -> MatValue {
        let (r, c) = (rows.len(), rows.first().map_or(0, Vec::len));
        let data = (0..c)
            .flat_map(|j| rows.iter().map(move |row| row[j]))
            .collect();
        MatValue::Double {
            dims: vec![r, c],
            data,
        }
    }

    /// A `1 x n` row vector.
    pub fn row(values: &[f64]) -> MatValue {
        MatValue::Double {
            dims: vec![1, values.len()],
            data: values.to_vec(),
        }
    }
}

fn element(out: &mut Vec<u8>, kind: u32, bytes: &[u8]) {
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(bytes);
    while !out.len().is_multiple_of(8) {
        out.push(0);
    }
}

fn matrix(name: &str, value: &MatValue) -> Vec<u8> {
    let mut body = Vec::new();
    let (class, dims) = match value {
        MatValue::Double { dims, .. } => (MX_DOUBLE, dims.clone()),
        MatValue::Struct(_) => (MX_STRUCT, vec![1, 1]),
    };
    let flags: Vec<u8> = [class, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    element(&mut body, MI_UINT32, &flags);
    let dims: Vec<u8> = dims
        .iter()
        .flat_map(|&d| (d as i32).to_le_bytes())
        .collect();
    element(&mut body, MI_INT32, &dims);
    element(&mut body, MI_INT8, name.as_bytes());
    match value {
        MatValue::Double { data, .. } => {
            let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
            element(&mut body, MI_DOUBLE, &bytes);
        }
        MatValue::Struct(fields) => {
            element(
                &mut body,
                MI_INT32,
                &(FIELD_NAME_LENGTH as i32).to_le_bytes(),
            );
            let mut names = Vec::new();
            for (field, _) in fields {
                let mut padded = field.as_bytes().to_vec();
                padded.resize(FIELD_NAME_LENGTH, 0);
                names.extend(padded);
            }
            element(&mut body, MI_INT8, &names);
            for (_, field) in fields {
                body.extend(matrix("", field));
            }
        }
    }
    let mut out = Vec::new();
    element(&mut out, MI_MATRIX, &body);
    out
}

/// Writes the variables to a MAT file at `path`.
pub fn write_mat(path: &Path, variables: &[(&str, MatValue)]) {
    let mut out = Vec::new();
    let mut header = b"MATLAB 5.0 MAT-file, written by the bkind3d test fixtures".to_vec();
    header.resize(116, b' ');
    out.extend(header);
    out.extend([0u8; 8]);
    out.extend(0x0100u16.to_le_bytes());
    out.extend(b"IM");
    for (name, value) in variables {
        out.extend(matrix(name, value));
    }
    std::fs::write(path, out).unwrap();
}
