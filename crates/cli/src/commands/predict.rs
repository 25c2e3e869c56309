//! `bkind3d predict`: 3D keypoints for every frame of every session of a dataset with a
//! trained run, from all or some of the cameras (`model::predict::dataset::predict_run_as`): per
//! session the `--format`s asked for (by default an anipose pose-3d CSV and an `.npz`; also an
//! NWB file with ndx-pose, a DeepLabCut-3D CSV beside the folder), the discovered
//! `skeleton.toml` and a `manifest.toml`; the NWB files' subject details and experimenter
//! from the options, over the dataset's `metadata.toml`. With `--shard I/N` (or in a Slurm
//! array job) it predicts one shard's chunks only, for `bkind3d merge` to assemble.

use crate::args::{DataArgs, Device};
use crate::progress;
use anyhow::Result;
use model::predict::dataset::{predict_run_as, Outputs, BATCH};
use model::predict::shard::{check_chunk_frames, predict_shard, shards_dir, CHUNK_FRAMES};
use model::PredictRun;
use predictions::{Format, Smoothing, SubjectDetails};
use run::RunConfig;
use run::Shard;
use std::path::PathBuf;

/// Arguments of `bkind3d predict`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: Options,
    /// Predict only shard I of N (0 <= I < N) of the work, chunks of at most --chunk-frames
    /// frames of a session, into OUT.shards, skipping chunks already there; `bkind3d merge` with the
    /// same options then writes OUT. Default in a Slurm array job: the task's
    /// SLURM_ARRAY_TASK_ID (from SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT.
    #[arg(long)]
    shard: Option<Shard>,
    /// Frames per chunk of a sharded prediction: a multiple of 16 (the batch); every shard of
    /// one prediction uses the first shard's.
    #[arg(long, default_value_t = CHUNK_FRAMES, value_parser = parse_chunk_frames)]
    chunk_frames: usize,
}

fn parse_chunk_frames(text: &str) -> Result<usize, String> {
    let frames: usize = text
        .parse()
        .map_err(|_| format!("'{text}' is not a number"))?;
    check_chunk_frames(frames).map(|()| frames)
}

/// What `predict` and `merge` share: the run, the data, the cameras and the files to write.
#[derive(clap::Args)]
pub struct Options {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    run: PathBuf,
    /// Predict with the run's checkpoint of this step (RUN/checkpoints/step-N.json) instead of
    /// its final weights (or, before training finished, its latest checkpoint).
    #[arg(long, value_name = "N")]
    step: Option<u64>,
    /// Dataset to predict (default: the one the run was trained on).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Cameras to infer from, comma-separated, any of the dataset's (default: those the run
    /// was trained on, which are all unless `train --cameras` chose some).
    #[arg(long, value_delimiter = ',')]
    cameras: Option<Vec<String>>,
    /// Output folder (default: RUN/predictions).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Files to write per session, comma-separated: anipose (<session>.csv, the pose-3d CSV
    /// keypoint-MoSeq reads), npz (<session>.npz, what evaluate and report read), nwb
    /// (<session>.nwb, NWB with ndx-pose), dlc3d (OUT-dlc3d/<session>.csv beside the output
    /// folder, DeepLabCut-3D).
    #[arg(long, value_delimiter = ',', default_value = "anipose,npz", value_parser = parse_format)]
    format: Vec<Format>,
    /// The subjects' species in the NWB files, a Latin binomial (`Mus musculus`) or an NCBI
    /// taxonomy URL (over the dataset's metadata.toml).
    #[arg(long)]
    species: Option<String>,
    /// The subjects' age in the NWB files, an ISO 8601 duration since birth (`P90D`, `P12W`)
    /// (over the dataset's metadata.toml).
    #[arg(long)]
    age: Option<String>,
    /// The subjects' sex in the NWB files: M, F, U (unknown) or O (other) (over the
    /// dataset's metadata.toml; default U).
    #[arg(long)]
    sex: Option<String>,
    /// Who recorded, `Last, First`, for the NWB files; repeat for several (in place of the
    /// dataset's metadata.toml's).
    #[arg(long)]
    experimenter: Vec<String>,
    /// Smoothing of each keypoint's track over time: none (frame by frame, as the network
    /// predicts), butterworth (a zero-phase low-pass, Pose2Sim's filter: order
    /// --smooth-order at --smooth-cutoff Hz; a run of frames no longer than the filter's
    /// padding, 15 frames at order 4, is left as predicted) or kalman (a constant-velocity
    /// Kalman and Rauch-Tung-Striebel smoother with its gain 0.5 at --smooth-cutoff Hz, as
    /// the Butterworth pair's; it fills gaps of up to 10 missing frames).
    #[arg(long, value_enum, default_value_t)]
    smooth: SmoothMethod,
    /// Cut-off frequency of --smooth butterworth or kalman, Hz (below half the frame rate).
    #[arg(long, default_value_t = predictions::smooth::DEFAULT_CUTOFF_HZ)]
    smooth_cutoff: f64,
    /// Order of each pass of --smooth butterworth: 2, 4, 6 or 8.
    #[arg(long, default_value_t = predictions::smooth::DEFAULT_ORDER)]
    smooth_order: usize,
    /// Where to run the network.
    #[arg(long, value_enum, default_value_t)]
    pub(crate) device: Device,
    #[command(flatten)]
    data_args: DataArgs,
}

fn parse_format(text: &str) -> Result<Format, String> {
    text.parse()
}

/// The smoothings `predict --smooth` offers.
#[derive(Clone, Copy, Debug, Default, clap::ValueEnum)]
pub enum SmoothMethod {
    /// Frame by frame, as the network predicts.
    #[default]
    None,
    /// A zero-phase Butterworth low-pass.
    Butterworth,
    /// A constant-velocity Kalman (RTS) smoother.
    Kalman,
}

impl Options {
    /// The smoothing the options ask for.
    fn smoothing(&self) -> Smoothing {
        match self.smooth {
            SmoothMethod::None => Smoothing::None,
            SmoothMethod::Butterworth => Smoothing::Butterworth {
                cutoff_hz: self.smooth_cutoff,
                order: self.smooth_order,
            },
            SmoothMethod::Kalman => Smoothing::Kalman {
                cutoff_hz: self.smooth_cutoff,
            },
        }
    }

    /// The prediction these options ask for and the files to write, after checking the
    /// subject details and warning when the subject tracks changed since training.
    pub fn request(&self) -> Result<(PredictRun, Outputs)> {
        let subject = SubjectDetails {
            species: self.species.clone(),
            sex: self.sex.clone(),
            age: self.age.clone(),
            description: None,
        };
        subject.check("predict --sex / --age")?;
        let config = RunConfig::read(&self.run)?;
        if self.data.as_ref().is_none_or(|d| *d == config.data) && self.data_args.tracks.is_none() {
            let changed = crate::commands::train::tracks_changed(&config);
            if !changed.is_empty() {
                eprintln!(
                    "warning: the subject tracks changed since {} was trained ({}): its cubes \
                     are placed on the new tracks",
                    self.run.display(),
                    changed.join("; ")
                );
            }
        }
        let mut data_options = self.data_args.apply(&config.data_options);
        if self.cameras.is_some() {
            // Cameras chosen here may be ones the run was not trained on.
            data_options.cameras = None;
        }
        let request = PredictRun {
            run: self.run.clone(),
            step: self.step,
            data: self.data.clone(),
            data_options: Some(data_options),
            cameras: self.cameras.clone(),
            out: self.out.clone(),
            batch_size: BATCH,
            stop: Some(crate::interrupt::stop_flag()),
        };
        let outputs = Outputs {
            formats: self.format.clone(),
            subject,
            experimenter: self.experimenter.clone(),
            smoothing: self.smoothing(),
        };
        Ok((request, outputs))
    }

    /// The formats asked for, by name, in the order `Format::ALL` lists them.
    pub fn format_names(&self) -> Vec<&'static str> {
        Format::ALL
            .iter()
            .filter(|f| self.format.contains(f))
            .map(|f| f.name())
            .collect()
    }
}

/// Runs `bkind3d predict`.
pub fn run(args: Args) -> Result<()> {
    let (request, outputs) = args.options.request()?;
    if let Some(shard) = crate::args::shard_or_slurm(args.shard, "predict")? {
        let done = predict_shard(
            &request,
            shard,
            args.chunk_frames,
            args.options.device.resolve()?,
            &mut progress::announce_prediction,
            &mut progress::callback("predicting", "frame sets"),
        )
        .map_err(crate::interrupt::prediction_error)?;
        let merge = "`bkind3d merge` with the same options writes the predictions";
        eprintln!("{}", done.summary(shard, "predicted", merge));
        return Ok(());
    }
    let args = &args.options;
    let predicted = predict_run_as(
        &request,
        &outputs,
        args.device.resolve()?,
        &mut progress::announce_prediction,
        &mut progress::callback("predicting", "frame sets"),
    )
    .map_err(crate::interrupt::prediction_error)?;
    eprintln!(
        "wrote keypoints of {} session(s) to {} ({})",
        predicted.sessions.len(),
        predicted.out.display(),
        args.format_names().join(", ")
    );
    let leftover = shards_dir(&predicted.out);
    if leftover.exists() {
        eprintln!(
            "note: {} holds the chunks of an earlier sharded prediction; `bkind3d merge` reads \
             them, this command did not",
            leftover.display()
        );
    }
    Ok(())
}
