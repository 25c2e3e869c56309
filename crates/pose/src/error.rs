//! The error of a pose file that could not be read or written, naming the file.

use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

/// A pose file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The file system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: io::Error,
    },
    /// A line that does not parse.
    #[error("{}: line {line}: {problem}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// A file whose content is not what the format requires.
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// Poses of shapes that do not go together (no joint, a position count that is not frames
    /// x joints, a repeated frame).
    #[error("{}: {source}", path.display())]
    Shape {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        #[source]
        source: crate::ShapeError,
    },
    /// A `.npz` that is not a readable zip archive, or one of its entries.
    #[error("{}: {what}: {source}", path.display())]
    Archive {
        /// The file.
        path: PathBuf,
        /// The archive or which entry of it.
        what: String,
        /// What the zip reader said.
        #[source]
        source: zip::result::ZipError,
    },
    /// A value that could not be written as TOML.
    #[error("{}: {what}{source}", path.display())]
    TomlEncode {
        /// The file it was for.
        path: PathBuf,
        /// What was being encoded (`cannot encode the skeleton: `), or nothing.
        what: &'static str,
        /// The encoder's error.
        #[source]
        source: toml::ser::Error,
    },
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}

impl FormatError {
    pub(crate) fn invalid(path: &Path, problem: impl Into<String>) -> FormatError {
        FormatError::Invalid {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }

    pub(crate) fn io(path: &Path, source: io::Error) -> FormatError {
        FormatError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Writes `path` atomically (see [`files::write_atomic_with`]).
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> io::Result<()>,
) -> Result<(), FormatError> {
    Ok(files::write_atomic_with(path, write)?)
}

/// A TOML parser's error as one line: `line L, column C: what` (the position of the error's
/// span in `text`; the parser's own multi-line rendering is not kept).
pub(crate) fn toml_problem(text: &str, error: &toml::de::Error) -> String {
    let message = error.message().trim_end().replace('\n', " ");
    match error.span() {
        Some(span) => {
            let mut offset = span.start.min(text.len());
            while !text.is_char_boundary(offset) {
                offset -= 1;
            }
            let before = &text[..offset];
            let line = before.matches('\n').count() + 1;
            let start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = before[start..].chars().count() + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}
