//! The error of the MAT-file reader: the file, the byte offset and what was wrong there.

use std::path::PathBuf;
use thiserror::Error;

/// A MAT file that could not be read.
#[derive(Debug, Error)]
pub enum MatError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}", path = .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The content is not a valid (or supported) MATLAB v5 / v7 MAT file.
    #[error("{path}: byte {offset}: {problem}", path = .path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Offset in the file (or in the decompressed element) where the problem was found.
        offset: usize,
        /// What is wrong.
        problem: String,
        /// The decompressor's error, for a corrupt compressed element.
        #[source]
        source: Option<flate2::DecompressError>,
    },
}
