//! `bkind3d label`: labelled videos of a run's predictions (`report::label_run`), as
//! anipose's `label-2d` / `label-3d` make them: per session and camera an mp4 of the recording
//! with the keypoints and skeleton drawn, and with `--skeleton-3d` one mp4 of the 3D skeleton
//! turning, into RUN/videos-labeled/<session>/. With `--shard I/N` (or in a Slurm array job)
//! it labels one shard's sessions, beside the other shards in the same folder.

use crate::args::PredictionsArgs;
use crate::interrupt::{self, Interrupted};
use crate::progress;
use anyhow::Result;
use report::label::{label_run, LabelError, LabelRun, LabelStyle};
use run::RunConfig;
use std::path::PathBuf;

/// Arguments of `bkind3d label`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    run: PathBuf,
    #[command(flatten)]
    inputs: PredictionsArgs,
    /// Sessions to label, comma-separated or repeated (default: all).
    #[arg(long, value_delimiter = ',', value_name = "S")]
    session: Option<Vec<String>>,
    /// Cameras to label, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    cameras: Option<Vec<String>>,
    /// Output folder (default: RUN/videos-labeled).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write <session>/skeleton-3d.mp4: the 3D keypoints and skeleton, the view turning.
    #[arg(long)]
    skeleton_3d: bool,
    /// Confidence drawn fully opaque; keypoints fade below it, to a quarter at half of it
    /// (default: each keypoint's median confidence over the session).
    #[arg(long, value_name = "C", value_parser = parse_confidence)]
    confident: Option<f64>,
    /// Frames narrower than this many pixels are enlarged by a whole factor (0: never; at
    /// most 4096).
    #[arg(long, default_value_t = LabelStyle::default().min_width, value_name = "PX",
          value_parser = clap::value_parser!(u32).range(0..=i64::from(report::label::MAX_VIDEO_SIDE)))]
    min_width: u32,
    /// Label only shard I of N (0 <= I < N) of the sessions, the I-th of every N, into the
    /// same folder as the other shards; no merge is needed. Default in a Slurm array job: the
    /// task's SLURM_ARRAY_TASK_ID (from SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT.
    #[arg(long)]
    shard: Option<run::Shard>,
}

/// A confidence: a number in (0, 1].
fn parse_confidence(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(c) if c > 0.0 && c <= 1.0 => Ok(c),
        _ => Err(format!("`{text}` is not a confidence in (0, 1]")),
    }
}

/// Runs `bkind3d label`.
pub fn run(args: Args) -> Result<()> {
    let config = RunConfig::read(&args.run)?;
    let request = LabelRun {
        run: args.run.clone(),
        data: args.inputs.data.clone(),
        data_options: Some(args.inputs.open_options(&config)),
        predictions: args.inputs.predictions.clone(),
        out: args.out.clone(),
        sessions: args.session.clone(),
        cameras: args.cameras.clone(),
        skeleton_3d: args.skeleton_3d,
        style: LabelStyle {
            confident: args.confident,
            min_width: args.min_width,
            ..LabelStyle::default()
        },
        shard: crate::args::shard_or_slurm(args.shard, "label")?,
    };
    let started = std::time::Instant::now();
    let summary = match label_run(
        &request,
        &mut |notes| {
            for note in notes {
                eprintln!("warning: {note}");
            }
        },
        Some(interrupt::stop_flag()),
        &mut progress::callback("labelling", "frames"),
    ) {
        Ok(summary) => summary,
        Err(LabelError::Interrupted) => {
            eprintln!("stopped: unfinished videos removed, finished ones kept");
            return Err(Interrupted.into());
        }
        Err(error) => return Err(error.into()),
    };
    let frames: usize = summary.videos.iter().map(|v| v.frames).sum();
    let seconds = started.elapsed().as_secs_f64();
    for video in &summary.videos {
        println!("{}", video.path.display());
    }
    eprintln!(
        "wrote {} video(s), {frames} frames in {seconds:.1} s ({:.1} frames/s), to {}",
        summary.videos.len(),
        frames as f64 / seconds.max(1e-9),
        summary.out.display()
    );
    Ok(())
}
