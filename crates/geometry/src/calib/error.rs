//! The error of every calibration reader and writer: always the file, and where possible the
//! section (camera) and field that was wrong.

use crate::matv5::MatError;
use std::path::PathBuf;
use thiserror::Error;

/// A calibration file that could not be read or written.
#[derive(Debug, Error)]
pub enum CalibError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}", path = .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("{path}: cannot write: {source}", path = .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is empty.
    #[error("{path}: the file is empty", path = .path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The file is not valid in its container format (TOML syntax, ...).
    #[error("{path}: {problem}", path = .path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        problem: String,
        /// The TOML parser's error, when it was one.
        #[source]
        source: Option<Box<toml::de::Error>>,
    },
    /// A field of one section (camera) is missing or invalid.
    #[error("{path}: [{section}] {field}: {problem}", path = .path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The section or camera (`cam_0`, `params{2}`, `cameras.Camera3`).
        section: String,
        /// The field (`matrix`, `rotation`, `K`, ...).
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// Two cameras share a name.
    #[error("{path}: duplicate camera name {name:?}", path = .path.display())]
    DuplicateCamera {
        /// The file.
        path: PathBuf,
        /// The repeated name.
        name: String,
    },
    /// The file holds no camera.
    #[error("{path}: no camera found ({hint})", path = .path.display())]
    NoCameras {
        /// The file.
        path: PathBuf,
        /// What was looked for.
        hint: String,
    },
    /// The format could not be recognized from the extension and content.
    #[error("{path}: unknown calibration format: {problem}", path = .path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Why no reader fits.
        problem: String,
    },
    /// The format does not store the image size and none was given.
    #[error(
        "{path}: {format} files do not store the image size; give it (e.g. --size 1328x1048)",
        path = .path.display()
    )]
    NeedsImageSize {
        /// The file.
        path: PathBuf,
        /// The format's name.
        format: &'static str,
    },
    /// A MATLAB file that could not be parsed.
    #[error(transparent)]
    Mat(#[from] MatError),
}

/// A failed atomic write (`files::write_atomic`) of a calibration file.
impl From<files::WriteError> for CalibError {
    fn from(error: files::WriteError) -> CalibError {
        CalibError::Write {
            path: error.path,
            source: error.source,
        }
    }
}
