//! The paper's protocol on a dataset's own split and ground truth: the regressor is fitted on
//! the train sessions and every number is computed on the validation and the test sessions
//! (settings are chosen on validation; test is what is reported). Ground truth is read
//! here, after training and prediction, and nowhere before; where the dataset has its
//! skeleton (`skeleton.toml`), the share of keypoints on the body is reported too.

use crate::error::ReportError;
use data::{Dataset, Split};
use eval::{evaluate_with_validation, Evaluation, EvaluationOptions, PoseSequence, SessionPoses};

/// Checks that `dataset` can be scored ([`score_dataset`]): a split naming train and test
/// sessions, each in the dataset with its ground truth, which reads. What `evaluate --run`
/// checks before it predicts anything.
pub fn check_scorable(dataset: &Dataset) -> Result<(), ReportError> {
    let split = split_of(dataset)?;
    for name in split
        .train
        .iter()
        .chain(&split.validation)
        .chain(&split.test)
    {
        truth_of(dataset, name)?;
    }
    Ok(())
}

/// The dataset's split, when it names train and test sessions.
fn split_of(dataset: &Dataset) -> Result<&Split, ReportError> {
    let Some(split) = &dataset.split else {
        return Err(ReportError::NoSplit {
            dataset: dataset.root.clone(),
        });
    };
    for (part, names) in [("train", &split.train), ("test", &split.test)] {
        if names.is_empty() {
            return Err(ReportError::EmptySplitPart {
                dataset: dataset.root.clone(),
                part,
            });
        }
    }
    Ok(split)
}

/// The ground truth of the split's session `name`, read from its file.
fn truth_of(dataset: &Dataset, name: &str) -> Result<PoseSequence, ReportError> {
    let session = dataset
        .session(name)
        .ok_or_else(|| ReportError::UnknownSession {
            dataset: dataset.root.clone(),
            session: name.to_string(),
        })?;
    session
        .ground_truth()?
        .ok_or_else(|| ReportError::NoGroundTruth {
            dataset: dataset.root.clone(),
            session: name.to_string(),
        })
}

/// Scores `predictions` (by session name) against the ground truth of `dataset`'s split.
/// Each session's ground truth is read once.
pub fn score_dataset(
    dataset: &Dataset,
    predictions: &[(String, PoseSequence)],
    options: &EvaluationOptions,
) -> Result<Evaluation, ReportError> {
    let root = &dataset.root;
    let split = split_of(dataset)?;
    let sessions = |names: &[String]| -> Result<Vec<SessionPoses>, ReportError> {
        names
            .iter()
            .map(|name| {
                let truth = truth_of(dataset, name)?;
                let prediction = predictions
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, p)| p.clone())
                    .ok_or_else(|| ReportError::NoPrediction(name.clone()))?;
                Ok(SessionPoses {
                    name: name.clone(),
                    prediction,
                    truth,
                })
            })
            .collect()
    };
    let test = sessions(&split.test)?;
    let mut options = options.clone();
    if options.bones.is_none() {
        options.bones = test
            .first()
            .and_then(|s| synth::skeleton::read_bones(&dataset.root, &s.truth.joint_names));
    }
    evaluate_with_validation(
        &sessions(&split.train)?,
        &sessions(&split.validation)?,
        &test,
        &options,
    )
    .map_err(|source| ReportError::Eval {
        dataset: root.clone(),
        source: Box::new(source),
    })
}
