//! `bkind3d check RUN`: the label-free quality figures of a run's predictions (`quality`):
//! per view the share of keypoint projections inside the subject's foreground and of frames
//! without the subject, per keypoint the temporal jitter while the subject is still and
//! moving and the share of frames where it swaps with another; a table or `--json`. It reads
//! the predictions, the cameras and the frames, never ground truth.

use crate::args::{parse_count, PredictionsArgs};
use crate::progress;
use anyhow::{bail, Context, Result};
use quality::{assess_session, Quality, QualityOptions, SessionFigures};
use run::RunConfig;
use std::path::PathBuf;

/// Which sessions to check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum SplitChoice {
    /// Every session with predictions.
    All,
    /// The train sessions (every session when the dataset has no split).
    Train,
    /// The validation sessions.
    Validation,
    /// The test sessions.
    Test,
}

/// Arguments of `bkind3d check`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`, with predictions written by `bkind3d predict`.
    run: PathBuf,
    #[command(flatten)]
    inputs: PredictionsArgs,
    /// Sessions to check: all, train, validation or test (of the dataset's split.toml).
    #[arg(long, value_enum, default_value = "all")]
    split: SplitChoice,
    /// Frames per session for the view figures, spread evenly (1 to 100000).
    #[arg(long, value_name = "N", default_value_t = quality::DEFAULT_FRAMES, value_parser = parse_frames)]
    frames: usize,
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
}

/// Parses a frame count from 1 to 100000.
fn parse_frames(text: &str) -> Result<usize, String> {
    match parse_count(text)? {
        n @ 1..=100_000 => Ok(n),
        n => Err(format!("`{n}` is out of range: give 1 to 100000 frames")),
    }
}

/// Runs `bkind3d check`.
pub fn run(args: Args) -> Result<()> {
    let config = RunConfig::read(&args.run)?;
    let folder = args.inputs.folder(&args.run);
    if !folder.is_dir() {
        bail!(
            "{}: no predictions folder; write it first with `bkind3d predict --run {}`",
            folder.display(),
            args.run.display()
        );
    }
    let options = args.inputs.open_options(&config);
    let dataset = config
        .dataset(args.inputs.dataset(&args.run).as_deref(), Some(&options))
        .open()?;
    let chosen = |name: &str| match (args.split, &dataset.split) {
        (SplitChoice::All, _) | (SplitChoice::Train, None) => true,
        (_, None) => false,
        (SplitChoice::Train, Some(split)) => split.is_train(name),
        (SplitChoice::Validation, Some(split)) => split.is_validation(name),
        (SplitChoice::Test, Some(split)) => split.is_test(name),
    };
    let quality_options = QualityOptions {
        frames: args.frames,
        ..QualityOptions::default()
    };
    let mut figures: Vec<SessionFigures> = Vec::new();
    let mut missing = Vec::new();
    for session in dataset.sessions.iter().filter(|s| chosen(&s.name)) {
        let Some(keypoints) = predictions::read_session(&folder, &session.name)? else {
            missing.push(session.name.clone());
            continue;
        };
        figures.push(
            assess_session(
                session,
                &keypoints.poses,
                &keypoints.source,
                &quality_options,
                &mut progress::callback("checking the views", "frames"),
            )
            .with_context(|| {
                format!(
                    "checking session {} of {}",
                    session.name,
                    dataset.root.display()
                )
            })?,
        );
    }
    if figures.is_empty() {
        bail!(
            "{}: no predictions of the {} sessions chosen ({}); write them with `bkind3d predict \
             --run {}`",
            folder.display(),
            format!("{:?}", args.split).to_lowercase(),
            missing.join(", "),
            args.run.display()
        );
    }
    if !missing.is_empty() {
        eprintln!(
            "note: no predictions of {} in {}",
            missing.join(", "),
            folder.display()
        );
    }
    let quality = Quality::new(&figures, &quality_options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&quality)?);
    } else {
        print!("{quality}");
    }
    Ok(())
}
