//! `bkind3d predict`: 3D keypoints for every frame of every session of a dataset with a
//! trained run, from all or some of the cameras (`model::predict_run`): per session an anipose
//! pose-3d CSV and an `.npz`, the discovered `skeleton.toml` and a `manifest.toml`.

use crate::args::{DataArgs, Device};
use crate::progress;
use anyhow::Result;
use model::{predict_run, PredictRun, RunConfig};
use std::path::PathBuf;

/// Arguments of `bkind3d predict`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    run: PathBuf,
    /// Dataset to predict (default: the one the run was trained on).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Cameras to infer from, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    cameras: Option<Vec<String>>,
    /// Output folder (default: RUN/predictions).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to run the network.
    #[arg(long, value_enum, default_value_t)]
    device: Device,
    #[command(flatten)]
    data_args: DataArgs,
}

/// Runs `bkind3d predict`.
pub fn run(args: Args) -> Result<()> {
    let config = RunConfig::read(&args.run)?;
    let request = PredictRun {
        run: args.run.clone(),
        data: args.data.clone(),
        data_options: Some(args.data_args.apply(&config.data_options)),
        cameras: args.cameras.clone(),
        out: args.out.clone(),
        batch_size: model::predictions::BATCH,
    };
    let predicted = predict_run(
        &request,
        args.device.resolve()?,
        &mut progress::announce_prediction,
        &mut progress::callback("predicting", "frame sets"),
    )?;
    eprintln!(
        "wrote keypoints of {} session(s) to {}",
        predicted.sessions.len(),
        predicted.out.display()
    );
    Ok(())
}
