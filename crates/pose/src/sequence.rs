//! A sequence of 3D poses on plain arrays: named joints, frame numbers, positions. The one
//! in-memory shape shared by predictions, ground truth and the file formats.

use nalgebra::Point3;
use std::collections::HashMap;

/// Poses of `J` named joints over `T` numbered frames.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseSequence {
    /// Joint names, `[J]`.
    pub joint_names: Vec<String>,
    /// Frame number of each pose, `[T]` (video frame index; need not start at 0 or be contiguous).
    pub frames: Vec<usize>,
    /// Positions in world units, `[T * J]` row-major (frame `t`, joint `j` at `t * J + j`);
    /// NaN marks a missing value.
    pub positions: Vec<[f64; 3]>,
}

/// Why a pose sequence could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShapeError {
    /// positions.len() != frames.len() * joint_names.len().
    #[error("{positions} positions do not fill {frames} frames of {joints} joints")]
    Size {
        /// Number of positions given.
        positions: usize,
        /// Number of frames.
        frames: usize,
        /// Number of joints.
        joints: usize,
    },
    /// The same frame number appears twice.
    #[error("frame {0} appears more than once")]
    DuplicateFrame(usize),
    /// No joints.
    #[error("no joints")]
    NoJoints,
}

impl PoseSequence {
    /// Checks that the shapes agree, that there is a joint and that frame numbers are unique.
    pub fn new(
        joint_names: Vec<String>,
        frames: Vec<usize>,
        positions: Vec<[f64; 3]>,
    ) -> Result<PoseSequence, ShapeError> {
        if joint_names.is_empty() {
            return Err(ShapeError::NoJoints);
        }
        if positions.len() != frames.len() * joint_names.len() {
            return Err(ShapeError::Size {
                positions: positions.len(),
                frames: frames.len(),
                joints: joint_names.len(),
            });
        }
        let sequence = PoseSequence {
            joint_names,
            frames,
            positions,
        };
        sequence.frame_index()?;
        Ok(sequence)
    }

    /// Generic joint names `kp00`, `kp01`, ... for `count` discovered keypoints.
    pub fn keypoint_names(count: usize) -> Vec<String> {
        (0..count).map(|j| format!("kp{j:02}")).collect()
    }

    /// Number of frames `T`.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// Number of joints `J`.
    pub fn num_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// The pose at row `t`, `[J]`.
    pub fn pose(&self, t: usize) -> &[[f64; 3]] {
        let j = self.num_joints();
        &self.positions[t * j..(t + 1) * j]
    }

    /// The pose at row `t` as points, `[J]`.
    pub fn points(&self, t: usize) -> Vec<Point3<f64>> {
        self.pose(t).iter().map(|&p| Point3::from(p)).collect()
    }

    /// The row holding frame number `frame`, if any.
    pub fn row_of_frame(&self, frame: usize) -> Option<usize> {
        self.frames.iter().position(|&f| f == frame)
    }

    /// True when any coordinate of the pose at row `t` is NaN or infinite.
    pub fn has_missing(&self, t: usize) -> bool {
        self.pose(t).iter().flatten().any(|v| !v.is_finite())
    }

    /// Row of each frame number.
    pub fn frame_index(&self) -> Result<HashMap<usize, usize>, ShapeError> {
        let mut index = HashMap::with_capacity(self.frames.len());
        for (row, &frame) in self.frames.iter().enumerate() {
            if index.insert(frame, row).is_some() {
                return Err(ShapeError::DuplicateFrame(frame));
            }
        }
        Ok(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_are_checked() {
        let names = PoseSequence::keypoint_names(2);
        assert_eq!(names, ["kp00", "kp01"]);
        let ok = PoseSequence::new(names.clone(), vec![3, 5], vec![[0.0; 3]; 4]).unwrap();
        assert_eq!(ok.pose(1).len(), 2);
        assert_eq!(ok.frame_index().unwrap()[&5], 1);
        assert_eq!(
            PoseSequence::new(names.clone(), vec![3, 5], vec![[0.0; 3]; 3]),
            Err(ShapeError::Size {
                positions: 3,
                frames: 2,
                joints: 2
            })
        );
        assert_eq!(
            PoseSequence::new(names, vec![3, 3], vec![[0.0; 3]; 4]),
            Err(ShapeError::DuplicateFrame(3))
        );
        assert_eq!(
            PoseSequence::new(vec![], vec![], vec![]),
            Err(ShapeError::NoJoints)
        );
    }

    #[test]
    fn missing_values_are_seen() {
        let mut s = PoseSequence::new(vec!["a".into()], vec![0, 1], vec![[1.0; 3]; 2]).unwrap();
        s.positions[1][2] = f64::NAN;
        assert!(!s.has_missing(0));
        assert!(s.has_missing(1));
    }
}
