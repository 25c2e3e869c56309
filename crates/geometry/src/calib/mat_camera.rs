//! Cameras stored as MATLAB structs in the row-vector convention (DANNCE, Rat7M):
//! pixel_row = [X 1] [R; t] K, so OpenCV's K and R are the transposes of the stored ones.
//! Fields are looked up by name, never by position.

use crate::calib::CalibError;
use crate::matv5::{StructArray, Value};
use crate::{Camera, Distortion};
use nalgebra::{Matrix3, Vector3};
use std::ops::RangeInclusive;
use std::path::Path;

/// Field names of one camera struct.
pub(crate) struct FieldNames {
    pub k: &'static str,
    pub r: &'static str,
    pub t: &'static str,
    pub radial: &'static str,
    pub tangential: &'static str,
}

/// One camera struct (element `index` of `fields`), named `section` in errors.
pub(crate) struct MatSection<'a> {
    pub path: &'a Path,
    pub section: String,
    pub fields: &'a StructArray,
    pub index: usize,
}

impl MatSection<'_> {
    pub fn error(&self, field: &str, problem: impl Into<String>) -> CalibError {
        CalibError::Field {
            path: self.path.to_path_buf(),
            section: self.section.clone(),
            field: field.to_string(),
            problem: problem.into(),
        }
    }

    fn get(&self, field: &str) -> Result<&Value, CalibError> {
        self.fields.field_of(self.index, field).ok_or_else(|| {
            self.error(
                field,
                format!(
                    "missing field (the struct has {:?})",
                    self.fields.field_names
                ),
            )
        })
    }

    /// A numeric array of finite numbers with a length in `lengths` (any vector shape).
    fn numbers(&self, field: &str, lengths: RangeInclusive<usize>) -> Result<Vec<f64>, CalibError> {
        let value = self.get(field)?;
        let numeric = value.as_numeric().ok_or_else(|| {
            self.error(
                field,
                format!("expected numbers, found {}", value.describe()),
            )
        })?;
        if !lengths.contains(&numeric.len()) {
            return Err(self.error(
                field,
                format!("expected {lengths:?} numbers, found {}", value.describe()),
            ));
        }
        if !numeric.real.iter().all(|x| x.is_finite()) {
            return Err(self.error(field, "holds a non-finite number"));
        }
        Ok(numeric.real.clone())
    }

    /// A 3x3 matrix as stored (MATLAB element (i, j) at (i, j)).
    fn matrix3(&self, field: &str) -> Result<Matrix3<f64>, CalibError> {
        let value = self.get(field)?;
        if value.as_numeric().map(|n| n.dims.as_slice()) != Some(&[3, 3]) {
            return Err(self.error(
                field,
                format!("expected a 3x3 matrix, found {}", value.describe()),
            ));
        }
        Ok(Matrix3::from_column_slice(&self.numbers(field, 9..=9)?))
    }

    /// The OpenCV camera of this struct, validated.
    pub fn camera(
        &self,
        name: String,
        size: [u32; 2],
        names: &FieldNames,
    ) -> Result<Camera, CalibError> {
        let radial = self.numbers(names.radial, 0..=3)?;
        let tangential = self.numbers(names.tangential, 0..=2)?;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        let camera = Camera {
            name,
            size,
            k: self.matrix3(names.k)?.transpose(),
            distortion: Distortion::Pinhole([
                at(&radial, 0),
                at(&radial, 1),
                at(&tangential, 0),
                at(&tangential, 1),
                at(&radial, 2),
            ]),
            r: self.matrix3(names.r)?.transpose(),
            t: Vector3::from_column_slice(&self.numbers(names.t, 3..=3)?),
        };
        camera.validate().map_err(|e| match e {
            crate::GeometryError::InvalidCamera { field, problem, .. } => {
                let stored = match field {
                    "k" => names.k,
                    "r" => names.r,
                    "t" => names.t,
                    "distortion" => names.radial,
                    other => other,
                };
                self.error(
                    stored,
                    format!("{problem} (after transposing from MATLAB's row-vector convention)"),
                )
            }
        })?;
        Ok(camera)
    }
}
