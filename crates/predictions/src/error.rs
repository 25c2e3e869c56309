//! Why a predictions folder could not be written or read.

use std::path::PathBuf;

/// Why a predictions folder could not be written or read; each names the file at fault.
#[derive(Debug, thiserror::Error)]
pub enum PredictionsError {
    /// A smoothing that does not suit the recording (its cut-off at or above half the frame
    /// rate).
    #[error("cannot smooth the keypoints: {0}")]
    Smoothing(#[from] smooth::SmoothError),
    /// No per-session format was asked for.
    #[error("no output format: name at least one of anipose, npz, nwb, dlc3d")]
    NoFormat,
    /// A session's cameras that do not form a rig (two with one name).
    #[error("{0}")]
    Cameras(geometry::DuplicateCamera),
    /// Keypoints that do not form a pose sequence (`what`: the keypoints of all sessions
    /// pooled).
    #[error("{what}: {source}")]
    Poses {
        /// Which keypoints.
        what: String,
        /// Why they are not a sequence.
        #[source]
        source: pose::ShapeError,
    },
    /// Skeleton edges naming keypoints the predictions do not have.
    #[error("skeleton: edge indices out of range")]
    SkeletonEdges,
    /// A folder could not be created, or a file read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The folder or a file of it could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// The output folder is not one `predict` may replace.
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// A pose CSV, keypoint archive or skeleton file could not be written or read.
    #[error(transparent)]
    Format(#[from] pose::FormatError),
    /// An NWB file or a DeepLabCut-3D CSV could not be written (the message names the file).
    #[error("{0}")]
    Export(export::ExportError),
    /// A `manifest.toml` that is not valid TOML or lacks a field.
    #[error("{}: not a predictions manifest: {}", .path.display(), .source.message())]
    Manifest {
        /// The `manifest.toml` read.
        path: PathBuf,
        /// The TOML error.
        #[source]
        source: toml::de::Error,
    },
    /// A dataset's `metadata.toml` that is not valid TOML or holds an unknown field.
    #[error("{}: not a bkind3d metadata file: {}", .path.display(), .source.message())]
    Metadata {
        /// The `metadata.toml` read.
        path: PathBuf,
        /// The TOML error.
        #[source]
        source: toml::de::Error,
    },
    /// A metadata value of the wrong form (a sex, an age, a start time).
    #[error("{origin}: {field} {value:?} is not {expected}")]
    MetadataValue {
        /// Where it came from: the file and table, or the option.
        origin: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A `[sessions.<name>]` table of `metadata.toml` naming no session of the dataset.
    #[error("{}: [sessions.{session}] names no session of the dataset", .path.display())]
    MetadataSession {
        /// The `metadata.toml` read.
        path: PathBuf,
        /// The session named.
        session: String,
    },
    /// The manifest could not be written as TOML.
    #[error("manifest: {0}")]
    ManifestText(#[source] toml::ser::Error),
}
