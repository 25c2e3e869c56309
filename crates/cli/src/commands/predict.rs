//! `bkind3d predict`: 3D keypoints for every frame of every session of a dataset with a
//! trained run, from all or some of the cameras (`model::predict::dataset::predict_run_as`): per
//! session the `--format`s asked for (by default an anipose pose-3d CSV and an `.npz`; also an
//! NWB file with ndx-pose, a DeepLabCut-3D CSV beside the folder), the discovered
//! `skeleton.toml` and a `manifest.toml`; the NWB files' subject details and experimenter
//! from the options, over the dataset's `metadata.toml`.

use crate::args::{DataArgs, Device};
use crate::progress;
use anyhow::Result;
use model::predict::dataset::{predict_run_as, Outputs, BATCH};
use model::PredictRun;
use predictions::{Format, Smoothing, SubjectDetails};
use run::RunConfig;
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
    /// predicts) or butterworth (a zero-phase low-pass, Pose2Sim's filter: order
    /// --smooth-order at --smooth-cutoff Hz). A run of frames no longer than the filter's
    /// padding (15 frames at order 4) is left as predicted.
    #[arg(long, value_enum, default_value_t)]
    smooth: SmoothMethod,
    /// Cut-off frequency of --smooth butterworth, Hz (below half the frame rate).
    #[arg(long, default_value_t = predictions::smooth::DEFAULT_CUTOFF_HZ)]
    smooth_cutoff: f64,
    /// Order of each pass of --smooth butterworth: 2, 4, 6 or 8.
    #[arg(long, default_value_t = predictions::smooth::DEFAULT_ORDER)]
    smooth_order: usize,
    /// Where to run the network.
    #[arg(long, value_enum, default_value_t)]
    device: Device,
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
}

impl Args {
    /// The smoothing the options ask for.
    fn smoothing(&self) -> Smoothing {
        match self.smooth {
            SmoothMethod::None => Smoothing::None,
            SmoothMethod::Butterworth => Smoothing::Butterworth {
                cutoff_hz: self.smooth_cutoff,
                order: self.smooth_order,
            },
        }
    }
}

/// Runs `bkind3d predict`.
pub fn run(args: Args) -> Result<()> {
    let subject = SubjectDetails {
        species: args.species.clone(),
        sex: args.sex.clone(),
        age: args.age.clone(),
        description: None,
    };
    subject.check("predict --sex / --age")?;
    let config = RunConfig::read(&args.run)?;
    if args.data.as_ref().is_none_or(|d| *d == config.data) && args.data_args.tracks.is_none() {
        let changed = crate::commands::train::tracks_changed(&config);
        if !changed.is_empty() {
            eprintln!(
                "warning: the subject tracks changed since {} was trained ({}): its cubes are \
                 placed on the new tracks",
                args.run.display(),
                changed.join("; ")
            );
        }
    }
    let mut data_options = args.data_args.apply(&config.data_options);
    if args.cameras.is_some() {
        // Cameras chosen here may be ones the run was not trained on.
        data_options.cameras = None;
    }
    let request = PredictRun {
        run: args.run.clone(),
        data: args.data.clone(),
        data_options: Some(data_options),
        cameras: args.cameras.clone(),
        out: args.out.clone(),
        batch_size: BATCH,
        stop: Some(crate::interrupt::stop_flag()),
    };
    let outputs = Outputs {
        formats: args.format.clone(),
        subject,
        experimenter: args.experimenter.clone(),
        smoothing: args.smoothing(),
    };
    let predicted = predict_run_as(
        &request,
        &outputs,
        args.device.resolve()?,
        &mut progress::announce_prediction,
        &mut progress::callback("predicting", "frame sets"),
    )
    .map_err(crate::interrupt::prediction_error)?;
    let formats: Vec<&str> = Format::ALL
        .iter()
        .filter(|f| args.format.contains(f))
        .map(|f| f.name())
        .collect();
    eprintln!(
        "wrote keypoints of {} session(s) to {} ({})",
        predicted.sessions.len(),
        predicted.out.display(),
        formats.join(", ")
    );
    Ok(())
}
