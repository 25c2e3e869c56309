//! Rat7M `mocap-sX-dY.mat`: `cameras`, a struct whose fields `Camera1` ... `Camera6` are
//! structs with `IntrinsicMatrix`, `rotationMatrix`, `translationVector`,
//! `RadialDistortion`, `TangentialDistortion` (and the per-frame `frame` array) in MATLAB's
//! row-vector convention. Cameras are taken by field name, never by field order.
//!
//! The file does not store the image size (1328 x 1048 in the released videos): the caller
//! gives it.

use crate::calib::mat_camera::{FieldNames, MatSection};
use crate::calib::CalibError;
use crate::matv5::{self, MatFile, Value};
use crate::rig::DuplicateCamera;
use crate::Rig;
use std::path::Path;

const FIELDS: FieldNames = FieldNames {
    k: "IntrinsicMatrix",
    r: "rotationMatrix",
    t: "translationVector",
    radial: "RadialDistortion",
    tangential: "TangentialDistortion",
};

/// Reads the cameras of a Rat7M file; `image_size` (`[width, height]`, the same for every
/// camera) is required because the file does not store it.
pub fn read(path: &Path, image_size: Option<[u32; 2]>) -> Result<Rig, CalibError> {
    from_mat(&matv5::read(path)?, path, image_size)
}

/// The rig of a parsed Rat7M file.
pub fn from_mat(
    mat: &MatFile,
    path: &Path,
    image_size: Option<[u32; 2]>,
) -> Result<Rig, CalibError> {
    let cameras = match mat.get("cameras") {
        Some(Value::Struct(s)) if s.len() == 1 => s,
        Some(other) => {
            return Err(CalibError::Field {
                path: path.to_path_buf(),
                section: "cameras".into(),
                field: "cameras".into(),
                problem: format!(
                    "expected a 1x1 struct of camera structs, found {}",
                    other.describe()
                ),
            })
        }
        None => {
            return Err(CalibError::NoCameras {
                path: path.to_path_buf(),
                hint: "no `cameras` variable".into(),
            })
        }
    };
    if cameras.field_names.is_empty() {
        return Err(CalibError::NoCameras {
            path: path.to_path_buf(),
            hint: "`cameras` has no fields".into(),
        });
    }
    let size = image_size.ok_or_else(|| CalibError::NeedsImageSize {
        path: path.to_path_buf(),
        format: "Rat7M",
    })?;
    let rig_cameras = cameras
        .field_names
        .iter()
        .map(|name| {
            let section = format!("cameras.{name}");
            match cameras.field(name) {
                Some(Value::Struct(fields)) if fields.len() == 1 => MatSection {
                    path,
                    section,
                    fields,
                    index: 0,
                }
                .camera(name.clone(), size, &FIELDS),
                other => Err(CalibError::Field {
                    path: path.to_path_buf(),
                    section,
                    field: name.clone(),
                    problem: format!(
                        "expected a 1x1 struct, found {}",
                        other.map_or("nothing".into(), Value::describe)
                    ),
                }),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Rig::new(rig_cameras).map_err(|DuplicateCamera(name)| CalibError::DuplicateCamera {
        path: path.to_path_buf(),
        name,
    })
}
