//! The evaluation protocol end to end on built sessions with known answers, and its errors.

use approx::assert_relative_eq;
use eval::evaluation::{CENTROID_ROW, HEADING_ROW, MODEL_ROW, TRUTH_ROW};
use eval::{
    evaluate, evaluate_with_validation, EvalError, EvaluationOptions, PoseSequence, Regressor,
    SessionPoses,
};

/// Two zero-centroid poses of 4 joints; both have extent 4.
const POSE_A: [[f64; 3]; 4] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 2.0, 0.0],
    [0.0, -2.0, 0.0],
];
const POSE_B: [[f64; 3]; 4] = [
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
    [2.0, 0.0, 0.0],
    [-2.0, 0.0, 0.0],
];
const JOINTS: [&str; 4] = ["nose", "tail", "left", "right"];

/// Ground truth alternating POSE_A / POSE_B at a moving centroid, frames `first..first + n`.
fn truth(first: usize, n: usize) -> PoseSequence {
    let mut positions = Vec::new();
    for t in 0..n {
        let template = if t % 2 == 0 { POSE_A } else { POSE_B };
        let centroid = [t as f64 * 3.0, (t * t % 7) as f64, 100.0 - t as f64];
        positions
            .extend(template.map(|p| [p[0] + centroid[0], p[1] + centroid[1], p[2] + centroid[2]]));
    }
    let names = JOINTS.iter().map(|s| s.to_string()).collect();
    PoseSequence::new(names, (first..first + n).collect(), positions).unwrap()
}

/// A linear, bias-free image of the truth: 3 keypoints that mix the joints.
fn predicted(truth: &PoseSequence) -> PoseSequence {
    let mut positions = Vec::new();
    for t in 0..truth.num_frames() {
        let g = truth.pose(t);
        positions.push([2.0 * g[0][1], -g[1][0] + g[2][2], 0.5 * g[3][2]]);
        positions.push([g[0][0] + g[1][1], g[2][0] - g[3][1], 3.0 * g[1][2]]);
        positions.push([g[2][1] + g[0][2], g[3][0], g[2][2] - g[0][0] + g[1][2]]);
    }
    PoseSequence::new(
        PoseSequence::keypoint_names(3),
        truth.frames.clone(),
        positions,
    )
    .unwrap()
}

fn session(name: &str, first: usize, n: usize) -> SessionPoses {
    let truth = truth(first, n);
    SessionPoses {
        name: name.to_string(),
        prediction: predicted(&truth),
        truth,
    }
}

fn splits() -> (Vec<SessionPoses>, Vec<SessionPoses>) {
    (
        vec![session("s1", 0, 40), session("s2", 100, 30)],
        vec![session("s3", 7, 20)],
    )
}

#[test]
fn known_answers_for_the_model_and_the_reference_rows() {
    let (train, test) = splits();
    let report = evaluate(&train, &test, &EvaluationOptions::default()).unwrap();
    let model = report.row(MODEL_ROW).unwrap();
    // The predictions are a linear image of the truth: the bias-free fit recovers it exactly.
    assert!(model.errors.mean.mpjpe < 1e-8, "{:?}", model.errors.mean);
    assert!(report.row(TRUTH_ROW).unwrap().errors.mean.mpjpe < 1e-8);
    assert!(report.train_fit.as_ref().unwrap().mpjpe < 1e-8);
    // The mean train pose is (A + B) / 2, off by |A - B| / 2 per joint in every frame.
    let centroid = report.row(CENTROID_ROW).unwrap();
    let half = std::f64::consts::SQRT_2 / 2.0;
    let expected = [half, half, 2.0 * half, 2.0 * half];
    for (joint, e) in centroid.errors.per_joint.iter().enumerate() {
        assert_relative_eq!(e.mpjpe, expected[joint], epsilon = 1e-12);
        assert_relative_eq!(e.mean_shift_mpjpe, expected[joint], epsilon = 1e-12);
    }
    assert_relative_eq!(
        centroid.errors.mean.mpjpe,
        0.75 * std::f64::consts::SQRT_2,
        epsilon = 1e-12
    );
    // Body extent 4 in every frame: % of body length is 25 x the error.
    assert_eq!(report.body_length.value, 4.0);
    assert_relative_eq!(
        centroid.percent_of_body_length.mpjpe,
        25.0 * centroid.errors.mean.mpjpe,
        epsilon = 1e-12
    );
    assert_eq!(report.train.used_frames, 70);
    assert_eq!(report.test.used_frames, 20);
    assert_eq!(report.joint_names, JOINTS);
    assert_eq!(report.prediction_joints, 3);
    let text = report.to_string();
    assert!(
        text.contains("centroid baseline") && text.contains("tail"),
        "{text}"
    );
}

#[test]
fn too_few_train_frames_for_a_regressor_are_said_under_the_table() {
    // 12 truth inputs (4 joints) and 9 model inputs (3 keypoints): 10 frames fit only the
    // model's, 40 both.
    let few = evaluate(
        &[session("s1", 0, 10)],
        &[session("s3", 7, 20)],
        &EvaluationOptions::default(),
    )
    .unwrap();
    assert_eq!(few.underdetermined(), [(TRUTH_ROW, 12)]);
    let text = few.to_string();
    assert!(
        text.contains("note: 10 train frames for the 12 inputs of the truth -> truth regressor")
            && text.contains("(and not 0)"),
        "{text}"
    );
    let (train, test) = splits();
    let enough = evaluate(&train, &test, &EvaluationOptions::default()).unwrap();
    assert!(enough.underdetermined().is_empty());
    assert!(!enough.to_string().contains("note:"));
}

#[test]
fn validation_is_scored_as_test_would_be_with_the_same_fit() {
    let (train, test) = splits();
    let validation = vec![scrambled(&session("s4", 3, 25))];
    let options = EvaluationOptions::default();
    let both = evaluate_with_validation(&train, &validation, &test, &options).unwrap();
    let alone = evaluate(&train, &test, &options).unwrap();
    let validation_as_test = evaluate(&train, &validation, &options).unwrap();
    assert_eq!(
        both.rows, alone.rows,
        "test rows do not depend on validation"
    );
    let scored = both.validation.as_ref().unwrap();
    assert_eq!(scored.rows, validation_as_test.rows);
    assert_eq!(scored.summary, validation_as_test.test);
    assert!(alone.validation.is_none());
    let names: Vec<&str> = both.rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, [MODEL_ROW, CENTROID_ROW, HEADING_ROW, TRUTH_ROW]);
    assert!(both.to_string().contains("validation split"), "{both}");
    let twice = vec![session("s1", 0, 5)];
    assert_eq!(
        evaluate_with_validation(&train, &twice, &test, &options),
        Err(EvalError::DuplicateSession("s1".into()))
    );
}

/// `session` with keypoints that are not a linear image of its truth.
fn scrambled(session: &SessionPoses) -> SessionPoses {
    let frames = session.prediction.frames.clone();
    let positions = (0..frames.len() * 3)
        .map(|i| [(i % 5) as f64, ((i * i) % 11) as f64, (i % 3) as f64 - 1.0])
        .collect();
    SessionPoses {
        prediction: PoseSequence::new(PoseSequence::keypoint_names(3), frames, positions).unwrap(),
        ..session.clone()
    }
}

#[test]
fn the_train_fit_is_the_model_row_scored_on_the_train_split() {
    // An exact fit on the train split, keypoints unrelated to the truth on the test split.
    let (train, test) = splits();
    let test: Vec<SessionPoses> = test.iter().map(scrambled).collect();
    let report = evaluate(&train, &test, &EvaluationOptions::default()).unwrap();
    assert!(report.train_fit.as_ref().unwrap().mpjpe < 1e-8);
    assert!(report.model().unwrap().errors.mean.mpjpe > 0.1);
    assert!(report.to_string().contains("model, train split"));

    // An inexact fit, scored on a copy of the train split: the same figures as the fit.
    let train: Vec<SessionPoses> = train.iter().map(scrambled).collect();
    let copies: Vec<SessionPoses> = train
        .iter()
        .map(|s| SessionPoses {
            name: format!("copy of {}", s.name),
            ..s.clone()
        })
        .collect();
    let report = evaluate(&train, &copies, &EvaluationOptions::default()).unwrap();
    let fit = report.train_fit.unwrap();
    let model = &report.model().unwrap().errors.mean;
    assert!(fit.mpjpe > 0.1, "{fit:?}");
    for (a, b) in [
        (fit.mpjpe, model.mpjpe),
        (fit.mean_shift_mpjpe, model.mean_shift_mpjpe),
        (fit.pmpjpe, model.pmpjpe),
        (fit.n_mpjpe, model.n_mpjpe),
    ] {
        assert_relative_eq!(a, b, epsilon = 1e-9);
    }
}

#[test]
fn incomplete_frames_are_excluded_and_counted() {
    let (mut train, mut test) = splits();
    train[0].truth.positions[5 * 4 + 2][1] = f64::NAN;
    train[1].prediction.positions[3 * 3][0] = f64::NAN;
    test[0].truth.positions[4 * 4][2] = f64::NAN;
    test[0].truth.positions[9 * 4 + 3][0] = f64::NAN;
    // Extra prediction frames (no ground truth) are ignored and counted.
    let extra = predicted(&truth(1000, 5));
    let p = &mut test[0].prediction;
    p.frames.extend(&extra.frames);
    p.positions.extend(&extra.positions);
    let report = evaluate(&train, &test, &EvaluationOptions::default()).unwrap();
    assert_eq!(report.train.excluded_truth_nan, 1);
    assert_eq!(report.train.excluded_prediction_nan, 1);
    assert_eq!(report.train.used_frames, 68);
    assert_eq!(report.test.excluded_truth_nan, 2);
    assert_eq!(report.test.used_frames, 18);
    assert_eq!(report.test.unmatched_prediction_frames, 5);
    let model = report.row(MODEL_ROW).unwrap();
    assert!(model.errors.mean.mpjpe < 1e-8 && model.errors.frames == 18);
    let centroid = report.row(CENTROID_ROW).unwrap();
    assert!(centroid.errors.mean.mpjpe.is_finite());
}

#[test]
fn other_regressors_and_a_given_body_length() {
    let (train, test) = splits();
    let options = EvaluationOptions {
        regressor: Regressor::Ridge { alpha: 1e-6 },
        body_length: Some(2.0),
        bones: None,
    };
    let report = evaluate(&train, &test, &options).unwrap();
    assert!(report.row(MODEL_ROW).unwrap().errors.mean.mpjpe < 1e-3);
    assert_eq!(report.body_length.value, 2.0);
    assert!(report.regressor.starts_with("ridge"));
    let bad = EvaluationOptions {
        body_length: Some(-1.0),
        ..EvaluationOptions::default()
    };
    assert_eq!(
        evaluate(&train, &test, &bad),
        Err(EvalError::BodyLength(-1.0))
    );
}

#[test]
fn bad_inputs_give_clear_errors() {
    let (train, test) = splits();
    let options = EvaluationOptions::default();
    assert_eq!(evaluate(&[], &test, &options), Err(EvalError::EmptyTrain));
    assert_eq!(evaluate(&train, &[], &options), Err(EvalError::EmptyTest));
    let twice = vec![session("s1", 0, 10)];
    assert_eq!(
        evaluate(&train, &twice, &options),
        Err(EvalError::DuplicateSession("s1".into()))
    );

    // The prediction lacks frames the truth has (different frame counts).
    let mut short = splits().1;
    let p = &mut short[0].prediction;
    p.frames.truncate(15);
    p.positions.truncate(15 * 3);
    let error = evaluate(&train, &short, &options).unwrap_err();
    assert_eq!(
        error,
        EvalError::MissingFrame {
            session: "s3".into(),
            frame: 22,
            prediction_frames: 15,
            truth_frames: 20
        }
    );
    assert!(error.to_string().contains("\"s3\"") && error.to_string().contains("frame 22"));

    // All-NaN ground truth.
    let mut blank = splits().1;
    blank[0]
        .truth
        .positions
        .iter_mut()
        .for_each(|p| p[0] = f64::NAN);
    let error = evaluate(&train, &blank, &options).unwrap_err();
    assert!(matches!(
        error,
        EvalError::NoUsableFrames {
            split: "test",
            frames: 20,
            truth_missing: 20,
            ..
        }
    ));

    // Sessions with different joints.
    let mut renamed = splits().1;
    renamed[0].truth.joint_names[1] = "tail_tip".into();
    let error = evaluate(&train, &renamed, &options).unwrap_err();
    assert!(error.to_string().contains("tail_tip"), "{error}");
    let mut fewer = splits().1;
    let t = &fewer[0].truth;
    let two = t
        .positions
        .chunks(4)
        .flat_map(|p| p[..2].to_vec())
        .collect();
    fewer[0].prediction =
        PoseSequence::new(PoseSequence::keypoint_names(2), t.frames.clone(), two).unwrap();
    assert!(matches!(
        evaluate(&train, &fewer, &options),
        Err(EvalError::JointMismatch {
            role: "prediction",
            ..
        })
    ));
}
