//! The one error type of the export writers; every variant names the file.

use std::path::{Path, PathBuf};

/// An export that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The input cannot be written in this format (lengths that disagree, names the format
    /// cannot hold, ...). Nothing was written.
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the input.
        problem: String,
    },
    /// The HDF5 library refused an operation. Nothing is left under the final name.
    #[error("{}: HDF5: {source}", path.display())]
    Hdf5 {
        /// The file that was to be written.
        path: PathBuf,
        /// What the HDF5 library said.
        #[source]
        source: hdf5::Error,
    },
    /// The file could not be written, flushed or renamed into place.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}

impl ExportError {
    /// The error of invalid input for `path`.
    pub(crate) fn invalid(path: &Path, problem: impl Into<String>) -> ExportError {
        ExportError::Invalid {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }

    /// The file this error is about.
    pub fn path(&self) -> &Path {
        match self {
            ExportError::Invalid { path, .. } | ExportError::Hdf5 { path, .. } => path,
            ExportError::Write(error) => &error.path,
        }
    }
}
