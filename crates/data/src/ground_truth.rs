//! 3D ground truth per session, stored in the pose CSV layout that `eval::formats` owns: a
//! `frame` column, then `<joint>_x,<joint>_y,<joint>_z` per joint in world units; NaN marks a
//! missing value. One reader and writer for ground truth and predictions alike.

use crate::error::DataError;
use std::path::Path;

/// Joint positions of a session's frames (`[T * J]` row-major, NaN allowed).
pub use eval::PoseSequence as GroundTruth;

/// Writes ground truth to `path` (temporary file, then renamed into place).
pub fn write_csv(truth: &GroundTruth, path: &Path) -> Result<(), DataError> {
    Ok(eval::formats::write_pose_csv(path, truth)?)
}

/// Reads a ground-truth CSV file.
pub fn read_csv(path: &Path) -> Result<GroundTruth, DataError> {
    Ok(eval::formats::read_pose_csv(path)?)
}
