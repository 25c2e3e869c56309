//! One recording's predicted keypoints and ground truth, as the protocol and the on-body share
//! take them.

use pose::PoseSequence;

/// One recording: what a method predicted and the ground truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionPoses {
    /// Session name (as in `split.toml`).
    pub name: String,
    /// Predicted keypoints, any number of joints (the same in every session).
    pub prediction: PoseSequence,
    /// Ground-truth joints; NaN marks a missing joint.
    pub truth: PoseSequence,
}
