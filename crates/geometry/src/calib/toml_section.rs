//! Typed access to one `[section]` of a TOML calibration, every error naming file, section
//! and field.

use crate::calib::CalibError;
use nalgebra::{Matrix3, Vector3};
use std::ops::RangeInclusive;
use std::path::Path;
use toml::{Table, Value};

/// One camera section of a TOML calibration file.
pub(crate) struct Section<'a> {
    pub path: &'a Path,
    pub name: &'a str,
    pub table: &'a Table,
}

impl Section<'_> {
    /// An error about `field` of this section.
    pub fn error(&self, field: &str, problem: impl Into<String>) -> CalibError {
        CalibError::Field {
            path: self.path.to_path_buf(),
            section: self.name.to_string(),
            field: field.to_string(),
            problem: problem.into(),
        }
    }

    /// The value of a required key.
    pub fn get(&self, field: &str) -> Result<&Value, CalibError> {
        self.table
            .get(field)
            .ok_or_else(|| self.error(field, "missing key"))
    }

    /// A finite number (TOML float or integer).
    fn number(&self, field: &str, value: &Value) -> Result<f64, CalibError> {
        let number = match value {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.error(
                    field,
                    format!("expected a number, found {}", other.type_str()),
                ))
            }
        };
        if number.is_finite() {
            Ok(number)
        } else {
            Err(self.error(field, format!("non-finite number {number}")))
        }
    }

    /// A flat array of finite numbers whose length is in `lengths`.
    pub fn numbers(
        &self,
        field: &str,
        lengths: RangeInclusive<usize>,
    ) -> Result<Vec<f64>, CalibError> {
        self.numbers_of(field, self.get(field)?, lengths)
    }

    fn numbers_of(
        &self,
        field: &str,
        value: &Value,
        lengths: RangeInclusive<usize>,
    ) -> Result<Vec<f64>, CalibError> {
        let Value::Array(items) = value else {
            return Err(self.error(
                field,
                format!("expected an array, found {}", value.type_str()),
            ));
        };
        if !lengths.contains(&items.len()) {
            let expected = if lengths.start() == lengths.end() {
                lengths.start().to_string()
            } else {
                format!("{} to {}", lengths.start(), lengths.end())
            };
            return Err(self.error(
                field,
                format!("expected {expected} numbers, found {}", items.len()),
            ));
        }
        items.iter().map(|v| self.number(field, v)).collect()
    }

    /// A 3x3 matrix written as three rows of three numbers.
    pub fn matrix3(&self, field: &str) -> Result<Matrix3<f64>, CalibError> {
        self.matrix3_of(field, self.get(field)?)
    }

    pub fn matrix3_of(&self, field: &str, value: &Value) -> Result<Matrix3<f64>, CalibError> {
        let shape_error =
            || self.error(field, "expected a 3x3 matrix (three rows of three numbers)");
        let Value::Array(rows) = value else {
            return Err(shape_error());
        };
        if rows.len() != 3
            || !rows
                .iter()
                .all(|r| matches!(r, Value::Array(a) if a.len() == 3))
        {
            return Err(shape_error());
        }
        let mut m = Matrix3::zeros();
        for (i, row) in rows.iter().enumerate() {
            for (j, x) in self.numbers_of(field, row, 3..=3)?.into_iter().enumerate() {
                m[(i, j)] = x;
            }
        }
        Ok(m)
    }

    /// A 3-vector.
    pub fn vector3(&self, field: &str) -> Result<Vector3<f64>, CalibError> {
        Ok(Vector3::from_column_slice(&self.numbers(field, 3..=3)?))
    }

    /// Image size `[width, height]`: two positive whole numbers (integers or floats like 1920.0).
    pub fn size(&self, field: &str) -> Result<[u32; 2], CalibError> {
        let values = self.numbers(field, 2..=2)?;
        let whole =
            |x: f64| (x >= 1.0 && x <= u32::MAX as f64 && x.fract() == 0.0).then_some(x as u32);
        match (whole(values[0]), whole(values[1])) {
            (Some(w), Some(h)) => Ok([w, h]),
            _ => Err(self.error(
                field,
                format!("{values:?} is not a positive whole [width, height]"),
            )),
        }
    }

    /// An optional boolean key.
    pub fn flag(&self, field: &str) -> Result<Option<bool>, CalibError> {
        match self.table.get(field) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(self.error(
                field,
                format!("expected true or false, found {}", other.type_str()),
            )),
        }
    }

    /// The camera name: the `name` key (string or integer), else the section name.
    pub fn camera_name(&self) -> Result<String, CalibError> {
        match self.table.get("name") {
            None => Ok(self.name.to_string()),
            Some(Value::String(s)) if !s.is_empty() => Ok(s.clone()),
            Some(Value::Integer(i)) => Ok(i.to_string()),
            Some(other) => Err(self.error(
                "name",
                format!("expected a non-empty string, found {other}"),
            )),
        }
    }
}
