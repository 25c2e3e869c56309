//! A session's ground truth, read only when it is asked for: by evaluation, by reports and by
//! the warnings of `data info`. Opening a dataset never parses a ground-truth file, so that a
//! missing, broken or foreign one cannot change or stop locating, training or predicting.

use crate::error::DataError;
use pose::{read_pose_csv, PoseSequence};
use std::path::{Path, PathBuf};

/// Where a session's ground truth is, if it has one.
#[derive(Clone, Debug, PartialEq)]
pub enum GroundTruth {
    /// The session has none.
    Absent,
    /// A pose CSV (`frame`, `<joint>_x/_y/_z`), read when asked for.
    Csv {
        /// The file.
        path: PathBuf,
        /// The session's frames: rows at or after it are dropped (views cut to their common
        /// length).
        frame_count: usize,
        /// Frames of the longest view: a row at or after it is an error.
        longest: usize,
    },
    /// Read already, with the rest of a file the layout had to parse anyway (Rat7M's mocap,
    /// Human3.6M's annotations).
    Loaded(PoseSequence),
}

impl GroundTruth {
    /// A CSV at `path` when it is a file, else [`GroundTruth::Absent`]; nothing is read.
    pub fn csv_if_present(path: &Path, frame_count: usize, longest: usize) -> GroundTruth {
        if path.is_file() {
            GroundTruth::Csv {
                path: path.to_path_buf(),
                frame_count,
                longest,
            }
        } else {
            GroundTruth::Absent
        }
    }

    /// True unless the session has none (without reading it).
    pub fn is_present(&self) -> bool {
        !matches!(self, GroundTruth::Absent)
    }

    /// The ground truth of session `session`, read and checked now (a file with frames past
    /// the session's is an error naming it); rows past the session's common frames dropped.
    pub fn load(&self, session: &str) -> Result<Option<PoseSequence>, DataError> {
        Ok(self.load_with_warning(session)?.0)
    }

    /// [`GroundTruth::load`], with what `data info` warns of without it being an error: rows
    /// past the session's common frames (views cut to their common length), dropped.
    pub fn load_with_warning(
        &self,
        session: &str,
    ) -> Result<(Option<PoseSequence>, Option<String>), DataError> {
        match self {
            GroundTruth::Absent => Ok((None, None)),
            GroundTruth::Loaded(truth) => Ok((Some(truth.clone()), None)),
            GroundTruth::Csv {
                path,
                frame_count,
                longest,
            } => {
                let truth = read_pose_csv(path)?;
                check_truth_frames(&truth, *longest, path, session)?;
                if truth.frames.iter().any(|f| f >= frame_count) {
                    let warning = format!(
                        "{}: ground truth cut to the common first {frame_count} frames",
                        path.display()
                    );
                    Ok((Some(truth_before(&truth, *frame_count)), Some(warning)))
                } else {
                    Ok((Some(truth), None))
                }
            }
        }
    }
}

/// Checks that ground truth read from `path` stays within the session's frames.
fn check_truth_frames(
    truth: &PoseSequence,
    frame_count: usize,
    path: &Path,
    session: &str,
) -> Result<(), DataError> {
    match truth.frames.iter().max() {
        Some(&last) if last >= frame_count => Err(DataError::layout(
            path,
            format!("has frame {last}, session {session} has {frame_count} frames"),
        )),
        _ => Ok(()),
    }
}

/// `truth` without its frames at or after `frame_count`.
fn truth_before(truth: &PoseSequence, frame_count: usize) -> PoseSequence {
    let joints = truth.joint_names.len();
    let rows: Vec<usize> = (0..truth.frames.len())
        .filter(|&r| truth.frames[r] < frame_count)
        .collect();
    PoseSequence {
        joint_names: truth.joint_names.clone(),
        frames: rows.iter().map(|&r| truth.frames[r]).collect(),
        positions: rows
            .iter()
            .flat_map(|&r| {
                truth.positions[r * joints..(r + 1) * joints]
                    .iter()
                    .copied()
            })
            .collect(),
    }
}
