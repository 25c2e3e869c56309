//! The variables of a Rat7M `mocap-sX-dY.mat` besides the cameras' calibration: `mocap`
//! (the markers, each `[T, 3]` in mm) and each camera's `frame` map (the video frame of
//! every mocap sample).

use crate::error::DataError;
use geometry::matv5::{MatFile, StructArray, Value};
use std::path::Path;

/// The 1x1 struct variable `name`, or an error naming the file and what it holds.
pub(super) fn struct_variable<'a>(
    mat: &'a MatFile,
    name: &str,
    path: &Path,
) -> Result<&'a StructArray, DataError> {
    match mat.get(name) {
        Some(Value::Struct(s)) if s.len() == 1 => Ok(s),
        other => Err(DataError::calibration_content(
            path,
            format!(
                "expected a 1x1 struct `{name}`, found {} (variables: {:?})",
                other.map_or("nothing".into(), Value::describe),
                mat.names()
            ),
        )),
    }
}

/// The markers of `mocap`.
pub(super) struct Markers {
    /// Marker names, in file order.
    pub names: Vec<String>,
    /// `positions[marker][sample]`, mm (NaN where missing).
    pub positions: Vec<Vec<[f64; 3]>>,
    /// Number of mocap samples (the same for every marker).
    pub samples: usize,
}

/// The markers of the `mocap` struct: each field a `[T, 3]` array, all with the same T.
pub(super) fn read_markers(mocap: &StructArray, path: &Path) -> Result<Markers, DataError> {
    let mut samples = None;
    let mut markers = Vec::with_capacity(mocap.field_names.len());
    for name in &mocap.field_names {
        let bad = |problem: String| {
            DataError::calibration_content(path, format!("mocap.{name}: {problem}"))
        };
        let value = mocap.field(name).ok_or_else(|| bad("missing".into()))?;
        let numeric = value
            .as_numeric()
            .filter(|n| n.dims.len() == 2 && n.dims[1] == 3)
            .ok_or_else(|| {
                bad(format!(
                    "expected a [T, 3] array, found {}",
                    value.describe()
                ))
            })?;
        let t = numeric.dims[0];
        if *samples.get_or_insert(t) != t {
            return Err(bad(format!(
                "has {t} samples, other markers {}",
                samples.unwrap_or(0)
            )));
        }
        let column = |j: usize| &numeric.real[j * t..(j + 1) * t];
        let (x, y, z) = (column(0), column(1), column(2));
        markers.push((0..t).map(|i| [x[i], y[i], z[i]]).collect());
    }
    let samples =
        samples.ok_or_else(|| DataError::calibration_content(path, "`mocap` has no markers"))?;
    Ok(Markers {
        names: mocap.field_names.clone(),
        positions: markers,
        samples,
    })
}

/// `cameras.<camera>.frame`: the video frame of every mocap sample (`None` for NaN or
/// negative values).
pub(super) fn frame_map(
    cameras: &StructArray,
    camera: &str,
    samples: usize,
    path: &Path,
) -> Result<Vec<Option<usize>>, DataError> {
    let bad = |problem: String| {
        DataError::calibration_content(path, format!("cameras.{camera}.frame: {problem}"))
    };
    let frame = cameras
        .field(camera)
        .and_then(Value::as_struct)
        .and_then(|s| s.field("frame"))
        .ok_or_else(|| bad("missing (the video frame of every mocap sample)".into()))?;
    let numeric = frame
        .as_numeric()
        .ok_or_else(|| bad(format!("expected numbers, found {}", frame.describe())))?;
    if numeric.len() != samples {
        return Err(bad(format!(
            "has {} entries, `mocap` has {samples} samples",
            numeric.len()
        )));
    }
    Ok(numeric
        .real
        .iter()
        .map(|&f| (f.is_finite() && f >= 0.0 && f.fract() == 0.0).then_some(f as usize))
        .collect())
}
