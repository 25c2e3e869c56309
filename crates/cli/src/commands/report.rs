//! `bkind3d report`: the HTML page of a run with its PNGs (`report::write_run_report`): loss
//! curves, keypoints and skeleton over every camera next to the true joints, 3D views, edge
//! weights, per-joint errors and metrics, the label-free quality figures of `bkind3d check`;
//! `--video` adds an mp4 of the overlays. Ctrl-C or
//! SIGTERM stops before the next frame with status 130, writing nothing (no ffmpeg is left).

use crate::args::PredictionsArgs;
use crate::interrupt::{self, Interrupted};
use anyhow::Result;
use report::{write_run_report, ReportError, RunReportOptions};
use run::RunConfig;
use std::path::PathBuf;

/// Arguments of `bkind3d report`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    run: PathBuf,
    #[command(flatten)]
    inputs: PredictionsArgs,
    /// Output folder (default: RUN/report).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Test frames overlaid on every camera (0 to 100).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(0..=100))]
    frames: u64,
    /// Frames per test session for the label-free quality figures (those of `bkind3d
    /// check`; 0 leaves them out, up to 100000).
    #[arg(long, value_name = "N", default_value_t = report::DEFAULT_QUALITY_FRAMES as u64,
          value_parser = clap::value_parser!(u64).range(0..=100_000))]
    quality_frames: u64,
    /// Also write overlay.mp4: every frame of the first test session (needs `ffmpeg`).
    #[arg(long)]
    video: bool,
}

/// Runs `bkind3d report`.
pub fn run(args: Args) -> Result<()> {
    let config = RunConfig::read(&args.run)?;
    let summary = match write_run_report(&RunReportOptions {
        run: args.run,
        data: args.inputs.data.clone(),
        data_options: Some(args.inputs.open_options(&config)),
        out: args.out,
        predictions: args.inputs.predictions.clone(),
        frames: args.frames as usize,
        quality_frames: args.quality_frames as usize,
        video: args.video,
        stop: Some(interrupt::stop_flag()),
    }) {
        Ok(summary) => summary,
        Err(ReportError::Interrupted) => {
            eprintln!("interrupted: no report written (an existing report is kept)");
            return Err(Interrupted.into());
        }
        Err(error) => return Err(error.into()),
    };
    for note in &summary.notes {
        eprintln!("note: {note}");
    }
    eprintln!(
        "wrote {} with {} picture(s)",
        summary.written.index.display(),
        summary.written.images.len()
    );
    Ok(())
}
