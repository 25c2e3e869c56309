//! Why the quality figures of a session could not be computed.

use std::path::PathBuf;

/// Why the quality figures of a session could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum QualityError {
    /// Frames, the rig or the backgrounds could not be read.
    #[error(transparent)]
    Data(#[from] data::DataError),
    /// The keypoints do not fit the session (a frame past its end, another number of views).
    #[error("{source_file}: {problem}")]
    Mismatch {
        /// The predictions file the keypoints came from.
        source_file: PathBuf,
        /// What does not fit.
        problem: String,
    },
}
