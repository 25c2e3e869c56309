//! `bkind3d evaluate`: scores predicted keypoints (pose-3d CSVs or `.npz`, any tool's) against
//! ground truth with the paper's regression protocol; prints a table or `--json`.
//! `--run RUN --data DIR` is the short form that predicts with the run first; on a dataset
//! without ground truth it prints the label-free quality figures of `bkind3d check` instead.

use crate::args::{DataArgs, Device};
use crate::progress;
use anyhow::{bail, Context, Result};
use data::truth::GroundTruth;
use data::Dataset;
use eval::input::{read_prediction, read_truth};
use eval::{evaluate_with_validation, EvaluationOptions, MlpOptions, Regressor, SessionPoses};
use model::predict::dataset::{predict_run_as, Outputs, Predicted};
use model::PredictRun;
use predictions::Manifest;
use run::{RunConfig, RunPaths};
use std::path::{Path, PathBuf};

/// Which regressor maps the predicted keypoints to the ground-truth joints.
#[derive(Clone, Copy, clap::ValueEnum)]
enum RegressorKind {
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
    /// Ground truth: folders holding `<session>.csv` (`frame`, `<joint>_x/_y/_z`), or such
    /// files. Repeatable.
    #[arg(long, num_args = 1.., required_unless_present = "run", conflicts_with = "run")]
    gt: Vec<PathBuf>,
    /// split.toml naming the sessions: `train = [...]`, `validation = [...]` (optional),
    /// `test = [...]`.
    #[arg(long, required_unless_present = "run", conflicts_with = "run")]
    split: Option<PathBuf>,
    /// Short form: predict with this trained run (into RUN/predictions), then score against
    /// the dataset's own ground truth and split (without ground truth: the label-free
    /// quality figures of `bkind3d check`).
    #[arg(long, value_name = "RUN", requires = "data")]
    run: Option<PathBuf>,
    /// Dataset of the short form (`--run RUN --data DIR`).
    #[arg(long, value_name = "DIR", requires = "run")]
    data: Option<PathBuf>,
    /// Where to run the network (short form only).
    #[arg(long, value_enum, default_value_t)]
    device: Device,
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
    fn options(&self) -> EvaluationOptions {
        let regressor = match self.regressor {
            RegressorKind::Linear => Regressor::Linear,
            RegressorKind::Ridge => Regressor::Ridge { alpha: self.alpha },
            RegressorKind::Mlp => Regressor::Mlp(MlpOptions {
                hidden: self.mlp_hidden,
                steps: self.mlp_steps,
                learning_rate: self.mlp_learning_rate,
                seed: self.seed,
                ..MlpOptions::default()
            }),
        };
        EvaluationOptions {
            regressor,
            body_length: self.body_length,
            bones: None,
        }
    }

    fn sessions(&self, names: &[String]) -> Result<Vec<SessionPoses>> {
        names
            .iter()
            .map(|name| {
                let truth = read_truth(&self.gt, name)?;
                Ok(SessionPoses {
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
    let options = args.options();
    let evaluation = match (&args.run, &args.data, &args.split) {
        (Some(run), Some(data), _) => {
            let config = RunConfig::read(run)?;
            let data_options = args.data_args.apply(&config.data_options);
            // Everything scoring needs is checked before the predictions folder is touched.
            let dataset = config.dataset(Some(data), Some(&data_options)).open()?;
            let labelled = dataset
                .sessions
                .iter()
                .any(|s| !matches!(s.truth, GroundTruth::Absent));
            if labelled {
                report::score::check_scorable(&dataset)?;
            }
            let predicted = predict_for_evaluation(run, data, data_options, args.device)?;
            let dataset = &predicted.dataset;
            if let Some(warning) = data::cube::outside_warning(dataset, &dataset.scene) {
                eprintln!("warning: {warning}");
            }
            if !labelled {
                return print_label_free(dataset, &predicted.out, args.json);
            }
            report::score_dataset(dataset, &predicted.poses(), &options)?
        }
        (None, None, Some(split_path)) => {
            let split = pose::read_split(split_path)?;
            evaluate_with_validation(
                &args.sessions(&split.train)?,
                &args.sessions(&split.validation)?,
                &args.sessions(&split.test)?,
                &options,
            )
            .with_context(|| format!("evaluating with split {}", split_path.display()))?
        }
        _ => bail!("give --pred, --gt and --split, or --run RUN --data DIR"),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&evaluation)?);
    } else {
        print!("{evaluation}");
    }
    Ok(())
}

/// Predicts every session of `data` with the trained `run` into RUN/predictions, with the
/// formats and the smoothing an earlier predict chose (its NWB and DeepLabCut-3D files are
/// not dropped, its smoothed tracks stay smoothed).
fn predict_for_evaluation(
    run: &Path,
    data: &Path,
    data_options: data::OpenOptions,
    device: Device,
) -> Result<Predicted> {
    let request = PredictRun {
        run: run.to_path_buf(),
        step: None,
        data: Some(data.to_path_buf()),
        data_options: Some(data_options),
        cameras: None,
        out: None,
        batch_size: model::predict::dataset::BATCH,
        stop: Some(crate::interrupt::stop_flag()),
    };
    let outputs = match Manifest::read(&RunPaths::new(run).predictions) {
        Ok(earlier) => Outputs {
            formats: earlier.formats,
            smoothing: earlier.smoothing,
            ..Outputs::default()
        },
        Err(_) => Outputs::default(),
    };
    predict_run_as(
        &request,
        &outputs,
        device.resolve()?,
        &mut progress::announce_prediction,
        &mut progress::callback("predicting", "frame sets"),
    )
    .map_err(crate::interrupt::prediction_error)
}

/// For a dataset without ground truth: the label-free quality figures of the predictions in
/// `folder` (those `bkind3d check` prints) over its test sessions, every session when it has
/// no split.
fn print_label_free(dataset: &Dataset, folder: &Path, json: bool) -> Result<()> {
    eprintln!(
        "note: {} has no ground truth, so there is nothing to score against; these are the \
         label-free quality figures of the predictions (as `bkind3d check` measures them)",
        dataset.root.display()
    );
    let predicted = dataset
        .sessions
        .iter()
        .map(|s| predictions::read_session(folder, &s.name))
        .collect::<Result<Vec<_>, _>>()?;
    let stop = crate::interrupt::stop_flag();
    let quality =
        report::label_free_quality(dataset, &predicted, quality::DEFAULT_FRAMES, &|| {
            stop.load(std::sync::atomic::Ordering::SeqCst)
        })?
        .with_context(|| format!("{}: no predictions to check", folder.display()))?;
    if stop.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(crate::interrupt::Interrupted.into());
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&quality)?);
    } else {
        print!("{quality}");
    }
    Ok(())
}
