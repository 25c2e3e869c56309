//! `bkind3d evaluate`: scores predicted keypoints (pose-3d CSVs or `.npz`, any tool's) against
//! ground truth with the paper's regression protocol; prints a table or `--json`.
//! `--run RUN --data DIR` is the short form that predicts with the run first.

use super::data_args::DataArgs;
use super::predict::predict;
use super::train::parse_device;
use anyhow::{bail, Context, Result};
use data::Dataset;
use eval::input::{read_prediction, read_split, read_truth};
use eval::{evaluate, EvaluationOptions, MlpOptions, PoseSequence, Regressor, Report, Session};
use std::path::PathBuf;

/// Which regressor maps the predicted keypoints to the ground-truth joints.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum RegressorKind {
    /// Least squares without a bias term (the paper).
    Linear,
    /// Ridge with an intercept (the authors' Human3.6M script; see --alpha).
    Ridge,
    /// 2-layer perceptron, 50 hidden units (the paper's supplementary material).
    Mlp,
}

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Predictions: folders holding `<session>.npz` or `<session>.csv` (anipose pose-3d or
    /// ground-truth layout), or such files (the session is the file stem). Repeatable.
    #[arg(long, num_args = 1.., required_unless_present = "run", conflicts_with = "run")]
    pred: Vec<PathBuf>,
    /// Ground truth: folders holding `<session>.csv` (`frame`, `<joint>_x/_y/_z`), or such files.
    /// Repeatable.
    #[arg(long, num_args = 1.., required_unless_present = "run", conflicts_with = "run")]
    gt: Vec<PathBuf>,
    /// split.toml naming the sessions: `train = [...]`, `test = [...]`.
    #[arg(long, required_unless_present = "run", conflicts_with = "run")]
    split: Option<PathBuf>,
    /// Short form: predict with this trained run (into RUN/predictions), then score against
    /// the dataset's own ground truth and split.
    #[arg(long, value_name = "RUN", requires = "data")]
    run: Option<PathBuf>,
    /// Dataset of the short form (`--run RUN --data DIR`).
    #[arg(long, value_name = "DIR", requires = "run")]
    data: Option<PathBuf>,
    /// cpu, cuda, or auto (short form only).
    #[arg(long, default_value = "auto")]
    device: String,
    #[command(flatten)]
    data_args: DataArgs,
    /// The regressor, fitted on the train sessions only.
    #[arg(long, value_enum, default_value = "linear")]
    regressor: RegressorKind,
    /// Ridge penalty (--regressor ridge).
    #[arg(long, default_value_t = 1.0)]
    alpha: f64,
    /// MLP hidden units (--regressor mlp).
    #[arg(long, default_value_t = MlpOptions::default().hidden)]
    mlp_hidden: usize,
    /// MLP full-batch Adam steps (--regressor mlp).
    #[arg(long, default_value_t = MlpOptions::default().steps)]
    mlp_steps: usize,
    /// MLP initial learning rate (--regressor mlp).
    #[arg(long, default_value_t = MlpOptions::default().learning_rate)]
    mlp_learning_rate: f64,
    /// Seed of the MLP's initial weights (--regressor mlp).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Body length in world units for "% of body length" (default: measured from the train
    /// ground truth, the median over frames of the largest joint-to-joint distance).
    #[arg(long)]
    body_length: Option<f64>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

impl Args {
    fn regressor(&self) -> Regressor {
        match self.regressor {
            RegressorKind::Linear => Regressor::Linear,
            RegressorKind::Ridge => Regressor::Ridge { alpha: self.alpha },
            RegressorKind::Mlp => Regressor::Mlp(MlpOptions {
                hidden: self.mlp_hidden,
                steps: self.mlp_steps,
                learning_rate: self.mlp_learning_rate,
                seed: self.seed,
                ..MlpOptions::default()
            }),
        }
    }

    fn sessions(&self, names: &[String]) -> Result<Vec<Session>> {
        names
            .iter()
            .map(|name| {
                let truth = read_truth(&self.gt, name)?;
                Ok(Session {
                    name: name.clone(),
                    prediction: read_prediction(&self.pred, name)?,
                    truth,
                })
            })
            .collect()
    }
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<()> {
    let options = EvaluationOptions {
        regressor: args.regressor(),
        body_length: args.body_length,
    };
    let report = match (&args.run, &args.data, &args.split) {
        (Some(run), Some(data), _) => {
            let (dataset, poses) = predict(
                run,
                Some(data),
                &args.data_args,
                None,
                &run.join("predictions"),
                parse_device(&args.device)?,
            )?;
            score_dataset(&dataset, &poses, &options)?
        }
        (None, None, Some(split_path)) => {
            let split = read_split(split_path)?;
            let train = args.sessions(&split.train)?;
            let test = args.sessions(&split.test)?;
            evaluate(&train, &test, &options)
                .with_context(|| format!("evaluating with split {}", split_path.display()))?
        }
        _ => bail!("give --pred, --gt and --split, or --run RUN --data DIR"),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    Ok(())
}

/// The paper's protocol on a dataset's own split and ground truth: the regressor is fitted
/// on the train sessions and scored on the test sessions; `poses` are the predictions by
/// session name.
pub fn score_dataset(
    dataset: &Dataset,
    poses: &[(String, PoseSequence)],
    options: &EvaluationOptions,
) -> Result<Report> {
    let root = &dataset.root;
    let Some(split) = &dataset.split else {
        bail!("{}: no train/test split to evaluate with", root.display());
    };
    let sessions = |names: &[String]| -> Result<Vec<Session>> {
        names
            .iter()
            .map(|name| {
                let truth = dataset
                    .session(name)
                    .with_context(|| format!("{}: no session {name}", root.display()))?
                    .ground_truth
                    .clone()
                    .with_context(|| {
                        format!("{}: session {name} has no ground truth", root.display())
                    })?;
                let prediction = poses
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, p)| p.clone())
                    .with_context(|| format!("no prediction for session {name}"))?;
                Ok(Session {
                    name: name.clone(),
                    prediction,
                    truth,
                })
            })
            .collect()
    };
    evaluate(&sessions(&split.train)?, &sessions(&split.test)?, options)
        .with_context(|| format!("evaluating on {}", root.display()))
}
