//! Calibration files labs use, read into one [`Rig`]: anipose / aniposelib
//! `calibration.toml` (read and write), Pose2Sim `Calib.toml`, Qualisys `*.qca.txt`, DANNCE
//! `*dannce.mat` and Rat7M `mocap-*.mat`. [`load`] recognizes the format from the content.

pub mod anipose;
pub mod dannce;
mod error;
pub mod inspect;
mod mat_camera;
pub mod pose2sim;
pub mod qualisys;
pub mod rat7m;
mod toml_section;

pub use error::CalibError;

use crate::matv5;
use crate::units::{check_scene_units, LengthUnit, UnitMismatch};
use crate::Rig;
use std::fmt;
use std::path::Path;

/// The file formats [`load`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibFormat {
    /// anipose / aniposelib `calibration.toml`.
    Anipose,
    /// Pose2Sim `Calib*.toml` (metres).
    Pose2Sim,
    /// Qualisys `*.qca.txt` (XML, millimetres).
    Qualisys,
    /// DANNCE `*dannce.mat` / `*_label3d_dannce.mat` (`params` cell of camera structs).
    Dannce,
    /// Rat7M `mocap-sX-dY.mat` (`cameras.CameraN` structs).
    Rat7m,
}

impl CalibFormat {
    /// Human-readable name of the format.
    pub fn name(self) -> &'static str {
        match self {
            CalibFormat::Anipose => "anipose",
            CalibFormat::Pose2Sim => "Pose2Sim",
            CalibFormat::Qualisys => "Qualisys",
            CalibFormat::Dannce => "DANNCE",
            CalibFormat::Rat7m => "Rat7M",
        }
    }
}

impl fmt::Display for CalibFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A calibration read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The cameras, in natural name order.
    pub rig: Rig,
    /// The format the file was read as.
    pub format: CalibFormat,
    /// The world unit, where the format defines one (Pose2Sim: metres); `None` when the
    /// file does not say (see [`Calibration::check_units`] to catch mismatches).
    pub unit: Option<LengthUnit>,
}

impl Calibration {
    /// Checks that this calibration fits a scene `scene_extent` long in `unit`: first the
    /// unit the format declares, if any, then the spread of the camera centres
    /// ([`check_scene_units`]).
    pub fn check_units(&self, scene_extent: f64, unit: LengthUnit) -> Result<(), UnitMismatch> {
        if let Some(declared) = self.unit {
            if declared != unit {
                return Err(UnitMismatch::Declared {
                    declared,
                    expected: unit,
                    factor: declared.in_metres() / unit.in_metres(),
                });
            }
        }
        check_scene_units(&self.rig, scene_extent, unit)
    }
}

/// What [`load_with`] needs beyond the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Image size `[width, height]` of every camera, for formats that do not store it
    /// (DANNCE, Rat7M: reading those fails without it). Ignored by formats that store it.
    pub image_size: Option<[u32; 2]>,
}

/// Reads a calibration of any supported format, recognized from the content (a MAT file
/// with `params` or `cameras`, Qualisys XML, or TOML text of anipose or Pose2Sim).
pub fn load(path: &Path) -> Result<Calibration, CalibError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with options (the image size for the MATLAB formats).
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Calibration, CalibError> {
    let bytes = std::fs::read(path).map_err(|source| CalibError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(CalibError::Empty {
            path: path.to_path_buf(),
        });
    }
    if matv5::is_mat_file(&bytes) {
        let mat = matv5::parse(&bytes, path)?;
        let (format, rig) = if mat.get("params").is_some() {
            (
                CalibFormat::Dannce,
                dannce::from_mat(&mat, path, options.image_size)?,
            )
        } else if mat.get("cameras").is_some() {
            (
                CalibFormat::Rat7m,
                rat7m::from_mat(&mat, path, options.image_size)?,
            )
        } else {
            return Err(CalibError::UnknownFormat {
                path: path.to_path_buf(),
                problem: format!(
                    "a MAT file with neither `params` (DANNCE) nor `cameras` (Rat7M); it holds {:?}",
                    mat.names()
                ),
            });
        };
        return Ok(Calibration {
            rig,
            format,
            unit: None,
        });
    }
    let text = String::from_utf8(bytes).map_err(|_| CalibError::UnknownFormat {
        path: path.to_path_buf(),
        problem: "neither a MATLAB v5 MAT file nor UTF-8 text (TOML or Qualisys XML)".into(),
    })?;
    if qualisys::looks_like_qualisys(&text) {
        return Ok(Calibration {
            rig: qualisys::from_xml(&text, path)?,
            format: CalibFormat::Qualisys,
            unit: Some(qualisys::UNIT),
        });
    }
    let table = anipose::parse_table(&text, path)?;
    let rig = anipose::rig_from_table(&table, path)?;
    Ok(if pose2sim::looks_like_pose2sim(&table, path) {
        Calibration {
            rig,
            format: CalibFormat::Pose2Sim,
            unit: Some(pose2sim::UNIT),
        }
    } else {
        Calibration {
            rig,
            format: CalibFormat::Anipose,
            unit: None,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rigs::ring as rig;

    #[test]
    fn declared_units_are_compared_first() {
        let calibration = Calibration {
            rig: rig(1.0),
            format: CalibFormat::Pose2Sim,
            unit: Some(LengthUnit::Metre),
        };
        let error = calibration
            .check_units(1000.0, LengthUnit::Millimetre)
            .unwrap_err();
        assert_eq!(
            error,
            UnitMismatch::Declared {
                declared: LengthUnit::Metre,
                expected: LengthUnit::Millimetre,
                factor: 1000.0
            }
        );
        assert!(error.to_string().contains("multiply translations by 1000"));
        assert_eq!(calibration.check_units(1.0, LengthUnit::Metre), Ok(()));
    }
}
