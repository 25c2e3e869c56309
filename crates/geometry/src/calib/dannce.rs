//! DANNCE `*dannce.mat` / `*_label3d_dannce.mat`: `params`, a cell (or struct array) of one
//! struct per camera with `K`, `r`, `t`, `RDistort`, `TDistort` in MATLAB's row-vector
//! convention, and optionally `camnames`, a cell of camera names (else `Camera1`, ...).
//!
//! The files do not store the image size: the caller gives it.

use crate::calib::mat_camera::{FieldNames, MatSection};
use crate::calib::CalibError;
use crate::matv5::{self, MatFile, Value};
use crate::rig::DuplicateCamera;
use crate::Rig;
use std::path::Path;

const FIELDS: FieldNames = FieldNames {
    k: "K",
    r: "r",
    t: "t",
    radial: "RDistort",
    tangential: "TDistort",
};

/// Reads a DANNCE calibration; `image_size` (`[width, height]`, the same for every camera)
/// is required because the file does not store it.
pub fn read(path: &Path, image_size: Option<[u32; 2]>) -> Result<Rig, CalibError> {
    from_mat(&matv5::read(path)?, path, image_size)
}

/// The rig of a parsed DANNCE file.
pub fn from_mat(
    mat: &MatFile,
    path: &Path,
    image_size: Option<[u32; 2]>,
) -> Result<Rig, CalibError> {
    let field_error = |field: &str, problem: String| CalibError::Field {
        path: path.to_path_buf(),
        section: "params".into(),
        field: field.into(),
        problem,
    };
    let params = mat.get("params").ok_or_else(|| CalibError::NoCameras {
        path: path.to_path_buf(),
        hint: "no `params` variable".into(),
    })?;
    // Each camera: a struct array and the element index holding it.
    let structs: Vec<(&matv5::StructArray, usize)> = match params {
        Value::Cell(cell) => cell
            .cells
            .iter()
            .enumerate()
            .map(|(i, v)| match v.as_struct() {
                Some(s) if s.len() == 1 => Ok((s, 0)),
                _ => Err(field_error(
                    &format!("{{{}}}", i + 1),
                    format!("expected a 1x1 struct, found {}", v.describe()),
                )),
            })
            .collect::<Result<_, _>>()?,
        Value::Struct(s) => (0..s.len()).map(|i| (s, i)).collect(),
        other => {
            return Err(field_error(
                "params",
                format!("expected a cell of structs, found {}", other.describe()),
            ))
        }
    };
    if structs.is_empty() {
        return Err(CalibError::NoCameras {
            path: path.to_path_buf(),
            hint: "`params` is empty".into(),
        });
    }
    let names = camera_names(mat, structs.len(), path)?;
    let size = image_size.ok_or_else(|| CalibError::NeedsImageSize {
        path: path.to_path_buf(),
        format: "DANNCE",
    })?;
    let cameras = structs
        .iter()
        .zip(names)
        .enumerate()
        .map(|(i, ((fields, index), name))| {
            MatSection {
                path,
                section: format!("params{{{}}}", i + 1),
                fields,
                index: *index,
            }
            .camera(name, size, &FIELDS)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Rig::new(cameras).map_err(|DuplicateCamera(name)| CalibError::DuplicateCamera {
        path: path.to_path_buf(),
        name,
    })
}

/// Names from `camnames` (a cell of strings) when present, else `Camera1`, `Camera2`, ...
fn camera_names(mat: &MatFile, count: usize, path: &Path) -> Result<Vec<String>, CalibError> {
    let Some(value) = mat.get("camnames") else {
        return Ok((1..=count).map(|i| format!("Camera{i}")).collect());
    };
    let error = |problem: String| CalibError::Field {
        path: path.to_path_buf(),
        section: "camnames".into(),
        field: "camnames".into(),
        problem,
    };
    let names: Vec<String> = value
        .as_cell()
        .ok_or_else(|| {
            error(format!(
                "expected a cell of strings, found {}",
                value.describe()
            ))
        })?
        .cells
        .iter()
        .map(|c| {
            c.as_string()
                .ok_or_else(|| error(format!("expected a string, found {}", c.describe())))
        })
        .collect::<Result<_, _>>()?;
    if names.len() != count {
        return Err(error(format!(
            "{} names for {count} cameras in `params`",
            names.len()
        )));
    }
    Ok(names)
}
