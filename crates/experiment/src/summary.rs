//! The metrics of one run, taken from its evaluation (what `bkind3d evaluate --json` prints,
//! the [`eval::Evaluation`] type): every method row's mean errors, in world units and in % of
//! the body length, and the share of keypoints on the body, on the test split and, where the
//! evaluation scored one, on the validation split.

use eval::evaluation::{MethodResult, MODEL_ROW};
use eval::{Evaluation, Metrics, OnBody};
use serde::{Deserialize, Serialize};

/// The metrics of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The body length the percentages are of, world units.
    pub body_length: f64,
    /// On the test sessions.
    pub test: SplitMetrics,
    /// On the validation sessions, when the evaluation scored them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<SplitMetrics>,
}

/// The metrics of one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitMetrics {
    /// One per row of the evaluation, in its order: the model, then the baselines.
    pub methods: Vec<MethodMetrics>,
    /// Share in [0, 1] of discovered keypoints on the body (15 % of the body length).
    #[serde(default)]
    pub on_body: Option<f64>,
    /// The same at the tight tolerance (5 %).
    #[serde(default)]
    pub on_body_tight: Option<f64>,
}

/// The mean errors of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodMetrics {
    /// The evaluation row's name: `model`, `centroid baseline`, ...
    pub name: String,
    /// In world units.
    pub errors: Metrics,
    /// In % of the body length.
    pub percent_of_body_length: Metrics,
}

impl Summary {
    /// The metrics of the evaluation `json` (as `evaluate --json` prints it).
    pub fn from_evaluation(json: &serde_json::Value) -> Result<Summary, serde_json::Error> {
        let evaluation: Evaluation = serde_json::from_value(json.clone())?;
        let share = |on_body: &Option<OnBody>| on_body.as_ref().map(|o| o.share);
        Ok(Summary {
            body_length: evaluation.body_length.value,
            test: SplitMetrics {
                methods: evaluation.rows.iter().map(MethodMetrics::of).collect(),
                on_body: share(&evaluation.on_body),
                on_body_tight: share(&evaluation.on_body_tight),
            },
            validation: evaluation
                .validation
                .as_ref()
                .map(|validation| SplitMetrics {
                    methods: validation.rows.iter().map(MethodMetrics::of).collect(),
                    on_body: share(&validation.on_body),
                    on_body_tight: share(&validation.on_body_tight),
                }),
        })
    }
}

impl SplitMetrics {
    /// The model's row.
    pub fn model(&self) -> Option<&MethodMetrics> {
        self.method(MODEL_ROW)
    }

    /// The row named `name`.
    pub fn method(&self, name: &str) -> Option<&MethodMetrics> {
        self.methods.iter().find(|m| m.name == name)
    }

    /// Every row but the model's: the baselines (they do not depend on the model).
    pub fn baselines(&self) -> impl Iterator<Item = &MethodMetrics> {
        self.methods.iter().filter(|m| m.name != MODEL_ROW)
    }
}

impl MethodMetrics {
    fn of(row: &MethodResult) -> MethodMetrics {
        MethodMetrics {
            name: row.name.clone(),
            errors: row.errors.mean,
            percent_of_body_length: row.percent_of_body_length,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn metrics(base: f64) -> serde_json::Value {
        json!({"mpjpe": base, "mean_shift_mpjpe": base + 1.0, "pmpjpe": base + 2.0, "n_mpjpe": base + 3.0})
    }

    fn row(name: &str, base: f64) -> serde_json::Value {
        json!({
            "name": name,
            "errors": {"per_joint": [metrics(base)], "mean": metrics(base), "frames": 5},
            "percent_of_body_length": metrics(base / 4.0),
        })
    }

    fn split() -> serde_json::Value {
        json!({"sessions": ["s1"], "truth_frames": 5, "used_frames": 5, "excluded_truth_nan": 0,
               "excluded_prediction_nan": 0, "unmatched_prediction_frames": 0})
    }

    fn on_body(share: f64) -> serde_json::Value {
        json!({"share": share, "per_keypoint": [share], "tolerance": 6.0, "frames": 5})
    }

    /// An evaluation as `evaluate --json` prints it today.
    fn today() -> serde_json::Value {
        json!({
            "regressor": "linear", "joint_names": ["a"], "prediction_joints": 1,
            "body_length": {"value": 40.0, "definition": "given"},
            "train": split(), "test": split(),
            "rows": [row("model", 10.0), row("centroid baseline", 80.0), row("truth -> truth", 0.0)],
            "on_body": on_body(0.75),
            "train_fit": metrics(1.0),
        })
    }

    #[test]
    fn an_evaluation_of_today_has_test_metrics_and_no_validation() {
        let summary = Summary::from_evaluation(&today()).unwrap();
        assert_eq!(summary.body_length, 40.0);
        let model = summary.test.model().unwrap();
        assert_eq!(model.errors.mean_shift_mpjpe, 11.0);
        assert_eq!(model.percent_of_body_length.pmpjpe, 4.5);
        let baselines: Vec<_> = summary.test.baselines().map(|b| b.name.as_str()).collect();
        assert_eq!(baselines, ["centroid baseline", "truth -> truth"]);
        assert_eq!(summary.test.on_body, Some(0.75));
        assert_eq!(summary.test.on_body_tight, None);
        assert_eq!(summary.validation, None);
    }

    #[test]
    fn a_newer_evaluation_adds_validation_the_tight_tolerance_and_a_baseline() {
        let mut json = today();
        json["rows"]
            .as_array_mut()
            .unwrap()
            .push(row("heading-aware baseline", 20.0));
        json["on_body_tight"] = on_body(0.25);
        json["validation"] = json!({
            "summary": split(),
            "rows": [row("model", 12.0), row("heading-aware baseline", 22.0)],
            "on_body": on_body(0.5),
            "on_body_tight": on_body(0.125),
        });
        let summary = Summary::from_evaluation(&json).unwrap();
        assert_eq!(summary.test.on_body_tight, Some(0.25));
        assert_eq!(
            summary
                .test
                .method("heading-aware baseline")
                .unwrap()
                .errors
                .mpjpe,
            20.0
        );
        let validation = summary.validation.unwrap();
        assert_eq!(validation.model().unwrap().errors.mean_shift_mpjpe, 13.0);
        assert_eq!(validation.on_body, Some(0.5));
        assert_eq!(validation.on_body_tight, Some(0.125));
    }

    #[test]
    fn an_evaluation_with_a_missing_value_is_refused() {
        let mut json = today();
        json["rows"][0]["errors"]["mean"]["mpjpe"] = serde_json::Value::Null;
        assert!(Summary::from_evaluation(&json).is_err());
    }
}
