//! Why an evaluation could not be carried out: inconsistent predictions, ground truth or split.

/// An evaluation input that cannot be scored.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EvalError {
    /// No train session: the regressor has nothing to be fitted on.
    #[error(
        "the train split is empty: the regressor must be fitted on at least one train session"
    )]
    EmptyTrain,
    /// No test session.
    #[error("the test split is empty: there is nothing to score")]
    EmptyTest,
    /// A session named twice (in one split, or in both).
    #[error("session {0:?} appears more than once in the split (train and test must be disjoint)")]
    DuplicateSession(String),
    /// A ground-truth frame without a prediction.
    #[error(
        "session {session:?}: the prediction has no frame {frame}, which the ground truth has \
         (the prediction has {prediction_frames} frames, the ground truth {truth_frames})"
    )]
    MissingFrame {
        /// Session name.
        session: String,
        /// The frame number the prediction lacks.
        frame: usize,
        /// Frames in the prediction.
        prediction_frames: usize,
        /// Frames in the ground truth.
        truth_frames: usize,
    },
    /// Sessions whose predictions or truths do not have the same joints.
    #[error(
        "session {session:?}: the {role} has joints {found:?}, but session {reference:?} has \
         {expected:?}; every session must have the same joints"
    )]
    JointMismatch {
        /// `prediction` or `ground truth`.
        role: &'static str,
        /// Session that differs.
        session: String,
        /// Its joint names.
        found: Vec<String>,
        /// The first session, whose joints are the reference.
        reference: String,
        /// The reference joint names.
        expected: Vec<String>,
    },
    /// A split left with no frame to use.
    #[error(
        "the {split} split has no usable frame: of its {frames} ground-truth frames, \
         {truth_missing} have a missing (NaN) joint and {prediction_missing} a missing prediction"
    )]
    NoUsableFrames {
        /// `train` or `test`.
        split: &'static str,
        /// Ground-truth frames in the split.
        frames: usize,
        /// Frames excluded for NaN ground truth.
        truth_missing: usize,
        /// Frames excluded for a NaN prediction.
        prediction_missing: usize,
    },
    /// A body length that is not a positive finite number.
    #[error("the body length must be a positive finite number of world units, got {0}")]
    BodyLength(f64),
    /// A frame number that appears twice in one sequence.
    #[error("session {session:?}: frame {frame} appears more than once")]
    DuplicateFrame {
        /// Session name.
        session: String,
        /// The repeated frame number.
        frame: usize,
    },
    /// A sequence whose arrays do not agree.
    #[error("session {session:?}: {problem}")]
    Shape {
        /// Session name.
        session: String,
        /// What is wrong.
        problem: String,
    },
}
