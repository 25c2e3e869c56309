//! The outcome of an evaluation: metric rows (model, centroid and heading-aware baselines,
//! truth -> truth) on the test split and, where there is one, on the validation split,
//! per-joint tables and frame counts; serializable (`--json`, the `report` command) and
//! printable.

use crate::metrics::{ErrorTable, Metrics};
use crate::on_body::OnBody;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Name of the row of the chosen regressor applied to the predictions.
pub const MODEL_ROW: &str = "model";
/// Name of the reference row: the mean training pose placed at the true centroid.
pub const CENTROID_ROW: &str = "centroid baseline";
/// Name of the reference row that knows position and heading: the body-frame mean training
/// pose turned to the true heading and placed at the true centroid.
pub const HEADING_ROW: &str = "heading-aware baseline";
/// Name of the sanity row: the regressor fitted from the ground truth to itself.
pub const TRUTH_ROW: &str = "truth -> truth";
/// Label of the model's errors on the train split (the regressor's own fit), printed under
/// the test rows.
pub const TRAIN_FIT_ROW: &str = "model, train split";

/// The whole evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The regressor, described (see `Regressor::describe`).
    pub regressor: String,
    /// Ground-truth joint names, the order of every per-joint table, `[J_true]`.
    pub joint_names: Vec<String>,
    /// Joints per predicted pose (the regressor's input is `3 *` this).
    pub prediction_joints: usize,
    /// The body length errors are expressed against.
    pub body_length: BodyLength,
    /// Frames of the train split (the regressors are fitted on these only).
    pub train: SplitSummary,
    /// Frames of the test split (every metric is computed on these only).
    pub test: SplitSummary,
    /// One row per method on the test split: [`MODEL_ROW`], [`CENTROID_ROW`], [`HEADING_ROW`]
    /// (absent from evaluations written before it existed), [`TRUTH_ROW`].
    pub rows: Vec<MethodResult>,
    /// The share of discovered keypoints on the true skeleton's body (test split, within 15 %
    /// of the body length), when the skeleton's bones are known.
    #[serde(default)]
    pub on_body: Option<OnBody>,
    /// The same within 5 % of the body length.
    #[serde(default)]
    pub on_body_tight: Option<OnBody>,
    /// The same rows and shares on the validation split, when the split has one: the split
    /// that settings are chosen on.
    #[serde(default)]
    pub validation: Option<SplitScores>,
    /// The model row's mean errors on the train split, the regressor's own fitting data.
    /// Far below the test row, it says the regressor leans on correlations of the train
    /// sessions (for example heading against position) that the keypoints do not carry.
    #[serde(default)]
    pub train_fit: Option<Metrics>,
}

/// The body length and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyLength {
    /// In world units.
    pub value: f64,
    /// How it was obtained.
    pub definition: String,
}

/// Frame counts of one split.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SplitSummary {
    /// SessionPoses names.
    pub sessions: Vec<String>,
    /// Ground-truth frames in these sessions.
    pub truth_frames: usize,
    /// Frames used (complete ground truth and a complete prediction).
    pub used_frames: usize,
    /// Frames excluded because a ground-truth joint is NaN.
    pub excluded_truth_nan: usize,
    /// Frames with complete ground truth excluded because a predicted keypoint is NaN.
    pub excluded_prediction_nan: usize,
    /// Prediction frames that have no ground-truth frame (ignored).
    pub unmatched_prediction_frames: usize,
}

/// The rows and on-body shares of one scored split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitScores {
    /// Its frames.
    pub summary: SplitSummary,
    /// One row per method, as [`Evaluation::rows`].
    pub rows: Vec<MethodResult>,
    /// Keypoints on the body within 15 % of the body length.
    pub on_body: Option<OnBody>,
    /// Keypoints on the body within 5 % of the body length.
    pub on_body_tight: Option<OnBody>,
}

impl SplitScores {
    /// The row of the given name.
    pub fn row(&self, name: &str) -> Option<&MethodResult> {
        self.rows.iter().find(|r| r.name == name)
    }
}

/// The errors of one method on a scored split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    /// [`MODEL_ROW`], [`CENTROID_ROW`], [`HEADING_ROW`] or [`TRUTH_ROW`].
    pub name: String,
    /// Errors in world units, per joint and averaged.
    pub errors: ErrorTable,
    /// The averaged errors in % of the body length.
    pub percent_of_body_length: Metrics,
}

impl Evaluation {
    /// The row of the given name.
    pub fn row(&self, name: &str) -> Option<&MethodResult> {
        self.rows.iter().find(|r| r.name == name)
    }

    /// The row of the model ([`MODEL_ROW`]).
    pub fn model(&self) -> Option<&MethodResult> {
        self.row(MODEL_ROW)
    }
}

fn metric_values(m: &Metrics) -> [f64; 4] {
    [m.mpjpe, m.mean_shift_mpjpe, m.pmpjpe, m.n_mpjpe]
}

const HEADERS: [&str; 4] = ["MPJPE", "MPJPE-ms", "PMPJPE", "N-MPJPE"];

fn write_split(f: &mut fmt::Formatter<'_>, name: &str, s: &SplitSummary) -> fmt::Result {
    writeln!(
        f,
        "{name}: {} session(s) [{}]: {} ground-truth frames, {} used, {} excluded for NaN \
         ground truth, {} excluded for NaN prediction; {} prediction frames without ground truth",
        s.sessions.len(),
        s.sessions.join(", "),
        s.truth_frames,
        s.used_frames,
        s.excluded_truth_nan,
        s.excluded_prediction_nan,
        s.unmatched_prediction_frames
    )
}

fn write_row(f: &mut fmt::Formatter<'_>, label: &str, units: &Metrics, body: f64) -> fmt::Result {
    write!(f, "{label:<22}")?;
    for v in metric_values(units) {
        write!(f, " {v:>10.3}")?;
    }
    write!(f, "  |")?;
    for v in metric_values(&units.scaled(100.0 / body)) {
        write!(f, " {v:>9.2}%")?;
    }
    writeln!(f)
}

fn write_header(f: &mut fmt::Formatter<'_>, first: &str) -> fmt::Result {
    write!(f, "{first:<22}")?;
    for h in HEADERS {
        write!(f, " {h:>10}")?;
    }
    write!(f, "  |")?;
    for h in HEADERS {
        write!(f, " {h:>10}")?;
    }
    writeln!(f)
}

fn write_on_body(
    f: &mut fmt::Formatter<'_>,
    shares: [&Option<OnBody>; 2],
    body: f64,
) -> fmt::Result {
    for on_body in shares.into_iter().flatten() {
        writeln!(
            f,
            "keypoints on the body: {:.1} % (within {:.1} world units = {:.0} % of the body \
             length of a true bone, {} frames); per keypoint: {}",
            100.0 * on_body.share,
            on_body.tolerance,
            100.0 * on_body.tolerance / body,
            on_body.frames,
            on_body
                .per_keypoint
                .iter()
                .map(|s| format!("{:.0}%", 100.0 * s))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
    }
    Ok(())
}

impl Evaluation {
    /// The rows whose regressor has more inputs (3 per input joint) than train frames to fit
    /// it: (row name, inputs).
    pub fn underdetermined(&self) -> Vec<(&'static str, usize)> {
        [
            (MODEL_ROW, 3 * self.prediction_joints),
            (TRUTH_ROW, 3 * self.joint_names.len()),
        ]
        .into_iter()
        .filter(|(_, inputs)| self.train.used_frames < *inputs)
        .collect()
    }
}

impl fmt::Display for Evaluation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "regressor: {}", self.regressor)?;
        write_split(f, "train", &self.train)?;
        if let Some(validation) = &self.validation {
            write_split(f, "validation", &validation.summary)?;
        }
        write_split(f, "test", &self.test)?;
        writeln!(
            f,
            "body length: {:.3} world units ({})",
            self.body_length.value, self.body_length.definition
        )?;
        writeln!(
            f,
            "MPJPE-ms: MPJPE after removing the mean shift (the paper's MPJPE); PMPJPE: after \
             similarity alignment without reflection; N-MPJPE: after the optimal scale"
        )?;
        let body = self.body_length.value;
        if let Some(validation) = &self.validation {
            writeln!(
                f,
                "\nvalidation split (choose settings here), world units | % of body length"
            )?;
            write_header(f, "method")?;
            for row in &validation.rows {
                write_row(f, &row.name, &row.errors.mean, body)?;
            }
            write_on_body(f, [&validation.on_body, &validation.on_body_tight], body)?;
        }
        writeln!(f, "\ntest split, world units | % of body length")?;
        write_header(f, "method")?;
        for row in &self.rows {
            write_row(f, &row.name, &row.errors.mean, body)?;
        }
        if let Some(fit) = &self.train_fit {
            write_row(f, TRAIN_FIT_ROW, fit, body)?;
            writeln!(
                f,
                "(the regressor's fit on its own data; a test row far above it means the \
                 regressor leans on correlations of the train sessions)"
            )?;
        }
        write_on_body(f, [&self.on_body, &self.on_body_tight], body)?;
        for (row, inputs) in self.underdetermined() {
            writeln!(
                f,
                "note: {} train frames for the {inputs} inputs of the {row} regressor: too few \
                 to fit it, so its row is not what more frames would give{}",
                self.train.used_frames,
                if row == TRUTH_ROW { " (and not 0)" } else { "" }
            )?;
        }
        if let Some(model) = self.row(MODEL_ROW) {
            writeln!(
                f,
                "\nper joint ({MODEL_ROW}, test split), world units | % of body length"
            )?;
            write_header(f, "joint")?;
            for (name, m) in self.joint_names.iter().zip(&model.errors.per_joint) {
                write_row(f, name, m, body)?;
            }
        }
        Ok(())
    }
}
