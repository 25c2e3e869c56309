//! The paper's evaluation protocol: match predicted and true frames by number, drop incomplete
//! frames, fit the regressor on the train sessions, score the validation and the test
//! sessions, and compute the reference rows (centroid and heading-aware baselines, truth ->
//! truth) the same way.

use crate::baselines::{centroid_baseline, heading_baseline};
use crate::body::{body_extent, BODY_LENGTH_DEFINITION};
use crate::error::EvalError;
use crate::evaluation::{
    BodyLength, Evaluation, MethodResult, SplitScores, SplitSummary, CENTROID_ROW, HEADING_ROW,
    MODEL_ROW, TRUTH_ROW,
};
use crate::metrics::score;
use crate::on_body::{on_body, ON_BODY_FRACTION, ON_BODY_TIGHT_FRACTION};
use crate::regress::{Fitted, Regressor};
use crate::session::SessionPoses;
use nalgebra::DMatrix;
use pose::{PoseSequence, ShapeError};
use std::collections::HashSet;

/// Settings of [`evaluate`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EvaluationOptions {
    /// The regressor from predicted keypoints to true joints.
    pub regressor: Regressor,
    /// Body length in world units; `None` measures it from the train ground truth.
    pub body_length: Option<f64>,
    /// Bones of the true skeleton (pairs of true-joint indices), when known: the share of
    /// keypoints on the body is then reported ([`crate::on_body`]).
    pub bones: Option<Vec<(usize, usize)>>,
}

/// The complete frames of one split, matched and flattened.
struct SplitFrames {
    /// `[N * J_pred]` row-major.
    prediction: Vec<[f64; 3]>,
    /// `[N * J_true]` row-major.
    truth: Vec<[f64; 3]>,
    summary: SplitSummary,
}

impl SplitFrames {
    fn frames(&self) -> usize {
        self.summary.used_frames
    }
}

/// Scores `test` predictions after fitting `options.regressor` on `train`.
///
/// Frames are matched by frame number; every ground-truth frame must have a prediction
/// (extra prediction frames are counted and ignored). Frames whose ground truth has a NaN
/// joint, or whose prediction has a NaN keypoint, are excluded and counted.
pub fn evaluate(
    train: &[SessionPoses],
    test: &[SessionPoses],
    options: &EvaluationOptions,
) -> Result<Evaluation, EvalError> {
    evaluate_with_validation(train, &[], test, options)
}

/// [`evaluate`] that also scores `validation` (none when it is empty) with the same fitted
/// regressor and body length: settings are chosen on validation, test is reported.
pub fn evaluate_with_validation(
    train: &[SessionPoses],
    validation: &[SessionPoses],
    test: &[SessionPoses],
    options: &EvaluationOptions,
) -> Result<Evaluation, EvalError> {
    check_sessions(train, &[validation, test])?;
    let train_frames = collect_split("train", train)?;
    let reference = &train[0];
    let (pred_joints, true_joints) = (
        reference.prediction.num_joints(),
        reference.truth.num_joints(),
    );
    let body = match options.body_length {
        Some(value) if value.is_finite() && value > 0.0 => BodyLength {
            value,
            definition: "given".to_string(),
        },
        Some(value) => return Err(EvalError::BodyLength(value)),
        None => measured_body_length(train, true_joints)?,
    };

    let x_train = to_matrix(&train_frames.prediction, train_frames.frames());
    let y_train = to_matrix(&train_frames.truth, train_frames.frames());
    let fitted = options.regressor.fit(&x_train, &y_train);
    let train_fit = score(
        &from_matrix(&fitted.predict(&x_train)),
        &train_frames.truth,
        true_joints,
    )
    .mean;
    let scorer = Scorer {
        fitted: &fitted,
        sanity: options.regressor.fit(&y_train, &y_train),
        train_truth: &train_frames.truth,
        joints: true_joints,
        body: body.value,
        bones: options.bones.as_deref(),
    };
    let tested = scorer.score("test", test)?;
    let validation = if validation.is_empty() {
        None
    } else {
        Some(scorer.score("validation", validation)?)
    };
    Ok(Evaluation {
        on_body: tested.on_body,
        on_body_tight: tested.on_body_tight,
        train_fit: Some(train_fit),
        regressor: options.regressor.describe(),
        joint_names: reference.truth.joint_names.clone(),
        prediction_joints: pred_joints,
        body_length: body,
        train: train_frames.summary,
        test: tested.summary,
        rows: tested.rows,
        validation,
    })
}

/// What scoring a split needs from the train split.
struct Scorer<'a> {
    fitted: &'a Fitted,
    /// The regressor fitted from the truth to itself.
    sanity: Fitted,
    /// `[N * J]` complete train poses, for the baselines.
    train_truth: &'a [[f64; 3]],
    joints: usize,
    body: f64,
    bones: Option<&'a [(usize, usize)]>,
}

impl Scorer<'_> {
    /// Every row and the on-body shares on `sessions`.
    fn score(
        &self,
        split: &'static str,
        sessions: &[SessionPoses],
    ) -> Result<SplitScores, EvalError> {
        let frames = collect_split(split, sessions)?;
        let x = to_matrix(&frames.prediction, frames.frames());
        let y = to_matrix(&frames.truth, frames.frames());
        let row = |name: &str, predicted: &[[f64; 3]]| {
            let errors = score(predicted, &frames.truth, self.joints);
            MethodResult {
                name: name.to_string(),
                percent_of_body_length: errors.mean.scaled(100.0 / self.body),
                errors,
            }
        };
        let rows = vec![
            row(MODEL_ROW, &from_matrix(&self.fitted.predict(&x))),
            row(
                CENTROID_ROW,
                &centroid_baseline(self.train_truth, &frames.truth, self.joints),
            ),
            row(
                HEADING_ROW,
                &heading_baseline(self.train_truth, &frames.truth, self.joints),
            ),
            row(TRUTH_ROW, &from_matrix(&self.sanity.predict(&y))),
        ];
        let share = |fraction: f64| {
            self.bones
                .and_then(|bones| on_body(sessions, bones, fraction * self.body))
        };
        Ok(SplitScores {
            summary: frames.summary,
            rows,
            on_body: share(ON_BODY_FRACTION),
            on_body_tight: share(ON_BODY_TIGHT_FRACTION),
        })
    }
}

/// Non-empty train and test splits (`scored` ends with the test split), unique names, the same
/// joints in every session.
fn check_sessions(train: &[SessionPoses], scored: &[&[SessionPoses]]) -> Result<(), EvalError> {
    if train.is_empty() {
        return Err(EvalError::EmptyTrain);
    }
    if scored.last().is_none_or(|test| test.is_empty()) {
        return Err(EvalError::EmptyTest);
    }
    let mut names = HashSet::new();
    let reference = &train[0];
    for session in train
        .iter()
        .chain(scored.iter().flat_map(|split| split.iter()))
    {
        if !names.insert(session.name.as_str()) {
            return Err(EvalError::DuplicateSession(session.name.clone()));
        }
        let mismatch =
            |role, found: &PoseSequence, expected: &PoseSequence| EvalError::JointMismatch {
                role,
                session: session.name.clone(),
                found: found.joint_names.clone(),
                reference: reference.name.clone(),
                expected: expected.joint_names.clone(),
            };
        if session.truth.joint_names != reference.truth.joint_names {
            return Err(mismatch("ground truth", &session.truth, &reference.truth));
        }
        if session.prediction.num_joints() != reference.prediction.num_joints() {
            return Err(mismatch(
                "prediction",
                &session.prediction,
                &reference.prediction,
            ));
        }
    }
    Ok(())
}

/// Matches every session's frames and keeps the complete ones.
fn collect_split(split: &'static str, sessions: &[SessionPoses]) -> Result<SplitFrames, EvalError> {
    let rows: usize = sessions.iter().map(|s| s.truth.num_frames()).sum();
    let joints = |pick: fn(&SessionPoses) -> &PoseSequence| {
        sessions.first().map_or(0, |s| pick(s).num_joints())
    };
    let mut frames = SplitFrames {
        prediction: Vec::with_capacity(rows * joints(|s| &s.prediction)),
        truth: Vec::with_capacity(rows * joints(|s| &s.truth)),
        summary: SplitSummary::default(),
    };
    for session in sessions {
        let (prediction, truth) = (&session.prediction, &session.truth);
        let duplicate = |e| match e {
            ShapeError::DuplicateFrame(frame) => EvalError::DuplicateFrame {
                session: session.name.clone(),
                frame,
            },
            other => EvalError::Shape {
                session: session.name.clone(),
                problem: other.to_string(),
            },
        };
        let index = prediction.frame_index().map_err(duplicate)?;
        truth.frame_index().map_err(duplicate)?;
        let summary = &mut frames.summary;
        summary.sessions.push(session.name.clone());
        summary.truth_frames += truth.num_frames();
        let mut matched = 0;
        for (row, &frame) in truth.frames.iter().enumerate() {
            let Some(&pred_row) = index.get(&frame) else {
                return Err(EvalError::MissingFrame {
                    session: session.name.clone(),
                    frame,
                    prediction_frames: prediction.num_frames(),
                    truth_frames: truth.num_frames(),
                });
            };
            matched += 1;
            if truth.has_missing(row) {
                summary.excluded_truth_nan += 1;
            } else if prediction.has_missing(pred_row) {
                summary.excluded_prediction_nan += 1;
            } else {
                summary.used_frames += 1;
                frames
                    .prediction
                    .extend_from_slice(prediction.pose(pred_row));
                frames.truth.extend_from_slice(truth.pose(row));
            }
        }
        summary.unmatched_prediction_frames += prediction.num_frames() - matched;
    }
    if frames.frames() == 0 {
        let s = &frames.summary;
        return Err(EvalError::NoUsableFrames {
            split,
            frames: s.truth_frames,
            truth_missing: s.excluded_truth_nan,
            prediction_missing: s.excluded_prediction_nan,
        });
    }
    Ok(frames)
}

/// [`body_extent`] over the complete ground-truth frames of the train sessions.
fn measured_body_length(train: &[SessionPoses], joints: usize) -> Result<BodyLength, EvalError> {
    let complete: Vec<[f64; 3]> = train
        .iter()
        .flat_map(|s| {
            (0..s.truth.num_frames())
                .filter(|&t| !s.truth.has_missing(t))
                .flat_map(|t| s.truth.pose(t).iter().copied())
        })
        .collect();
    let value = body_extent(&complete, joints).unwrap_or(0.0);
    if value > 0.0 && value.is_finite() {
        Ok(BodyLength {
            value,
            definition: BODY_LENGTH_DEFINITION.to_string(),
        })
    } else {
        Err(EvalError::BodyLength(value))
    }
}

/// `[N * J]` positions -> `[N, 3 J]` matrix of flattened poses.
fn to_matrix(positions: &[[f64; 3]], frames: usize) -> DMatrix<f64> {
    let flat = positions.as_flattened();
    DMatrix::from_row_slice(frames, flat.len() / frames.max(1), flat)
}

/// `[N, 3 J]` matrix -> `[N * J]` positions.
fn from_matrix(matrix: &DMatrix<f64>) -> Vec<[f64; 3]> {
    let row_major = matrix.transpose();
    row_major
        .as_slice()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}
