//! Errors of the geometry core that are not tied to a file (see `calib::CalibError` for those).

use thiserror::Error;

/// A camera whose parameters are unusable.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeometryError {
    /// One field of a camera is invalid: non-finite, wrong structure, out of range.
    #[error("camera {camera:?}: {field}: {problem}")]
    InvalidCamera {
        /// The camera's name.
        camera: String,
        /// The offending field (`k`, `r`, `t`, `size`, `distortion`).
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
}
