//! The one error type of the data crate: every variant names the file or input that was wrong.

use std::path::PathBuf;

/// What went wrong while generating, writing or reading a dataset.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A file or folder could not be read, written, created or renamed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written (atomically: nothing half-written is left).
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// A TOML file could not be parsed or does not have the expected fields.
    #[error("{path}: invalid TOML: {message}")]
    Toml { path: PathBuf, message: String },
    /// A skeleton description is inconsistent (cycle, unknown parent, bad limits, ...).
    #[error("skeleton {source_name}: {message}")]
    Skeleton {
        source_name: String,
        message: String,
    },
    /// A skeleton name that is neither built in nor an existing file.
    #[error("unknown skeleton `{0}`: use `rodent`, `human` or the path of a skeleton TOML file")]
    UnknownSkeleton(String),
    /// A generator setting is out of range.
    #[error("invalid setting: {0}")]
    Config(String),
    /// An image could not be decoded or encoded.
    #[error("{path}: {message}")]
    Image { path: PathBuf, message: String },
    /// A calibration file could not be read or written.
    #[error("{path}: calibration: {message}")]
    Calibration { path: PathBuf, message: String },
    /// A ground-truth CSV or split file is malformed or could not be written.
    #[error(transparent)]
    PoseFile(#[from] pose::FormatError),
    /// The dataset folder does not have the expected layout or contents.
    #[error("{path}: {message}")]
    Layout { path: PathBuf, message: String },
    /// A frame was requested that the session does not have.
    #[error("session {session}: no frame {frame} for view {view} (it has {frame_count} frames, {views} views)")]
    FrameOutOfRange {
        session: String,
        view: usize,
        frame: usize,
        frame_count: usize,
        views: usize,
    },
    /// Encoding a video failed (ffmpeg missing or returning an error).
    #[error("video {path}: {message}")]
    Video { path: PathBuf, message: String },
}

impl DataError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> DataError {
        DataError::Io {
            path: path.into(),
            source,
        }
    }

    /// A layout problem at `path`.
    pub fn layout(path: impl Into<PathBuf>, message: impl Into<String>) -> DataError {
        DataError::Layout {
            path: path.into(),
            message: message.into(),
        }
    }
}
