//! Calibration files labs use, read into one [`Rig`]: anipose / aniposelib
//! `calibration.toml` (read and write), Pose2Sim `Calib.toml`, DANNCE `*dannce.mat` and
//! Rat7M `mocap-*.mat`. [`load`] recognizes the format from the extension and content.

pub mod anipose;
pub mod dannce;
mod error;
pub mod inspect;
mod mat_camera;
pub mod pose2sim;
pub mod rat7m;
mod toml_section;

pub use error::CalibError;

use crate::matv5;
use crate::units::LengthUnit;
use crate::Rig;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file formats [`load`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibFormat {
    /// anipose / aniposelib `calibration.toml`.
    Anipose,
    /// Pose2Sim `Calib*.toml` (metres).
    Pose2Sim,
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
    /// file does not say (see `units::check_scene_units` to catch mismatches).
    pub unit: Option<LengthUnit>,
}

/// What [`load_with`] needs beyond the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Image size `[width, height]` of every camera, for formats that do not store it
    /// (DANNCE, Rat7M: reading those fails without it). Ignored by formats that store it.
    pub image_size: Option<[u32; 2]>,
}

/// Reads a calibration of any supported format (see [`detect_format`]).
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
        problem: "neither a MATLAB v5 MAT file nor UTF-8 TOML text".into(),
    })?;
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

/// Writes `bytes` to a temporary file beside `path`, then renames it into place.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CalibError> {
    let error = |source| CalibError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut temporary = PathBuf::from(path);
    let file_name = path
        .file_name()
        .ok_or_else(|| error(std::io::Error::other("not a file path")))?;
    let mut temporary_name = std::ffi::OsString::from(".");
    temporary_name.push(file_name);
    temporary_name.push(format!(".{}.tmp", std::process::id()));
    temporary.set_file_name(temporary_name);
    let result = std::fs::File::create(&temporary)
        .and_then(|mut file| file.write_all(bytes).and_then(|()| file.sync_all()))
        .and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.map_err(error)
}
