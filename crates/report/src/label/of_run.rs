//! Labelled videos of a run: its dataset reopened as it was trained, its predictions folder
//! and the output folder inside the run by default.

use super::DEFAULT_FOLDER;
use super::{write_labelled_videos, LabelError, LabelOptions, LabelStyle, LabelledVideo};
use data::OpenOptions;
use predictions::Manifest;
use run::{RunConfig, RunPaths};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Labelled videos of a run's predictions: which run, data, predictions and output.
#[derive(Clone, Debug)]
pub struct LabelRun {
    /// The run folder.
    pub run: PathBuf,
    /// The dataset (default: the one the predictions manifest names, else the run's).
    pub data: Option<PathBuf>,
    /// How to open it (default: as the run was trained).
    pub data_options: Option<OpenOptions>,
    /// The predictions folder (default: `RUN/predictions`).
    pub predictions: Option<PathBuf>,
    /// The output folder (default: `RUN/videos-labeled`).
    pub out: Option<PathBuf>,
    /// Sessions (default: all of the dataset's).
    pub sessions: Option<Vec<String>>,
    /// Cameras (default: all).
    pub cameras: Option<Vec<String>>,
    /// Also the 3D skeleton turning.
    pub skeleton_3d: bool,
    /// How the labels look.
    pub style: LabelStyle,
    /// Only this shard's sessions (see [`super::LabelOptions::shard`]).
    pub shard: Option<run::Shard>,
}

/// What [`label_run`] wrote.
#[derive(Clone, Debug)]
pub struct LabelSummary {
    /// The output folder.
    pub out: PathBuf,
    /// The videos, session by session.
    pub videos: Vec<LabelledVideo>,
    /// What opening the data noted.
    pub notes: Vec<String>,
}

/// Opens the dataset of a run's predictions (as the run was trained: its scene kept) and
/// writes the labelled videos ([`write_labelled_videos`]); `announce(notes)` is told what
/// opening the data noted before the first frame.
pub fn label_run(
    request: &LabelRun,
    announce: &mut dyn FnMut(&[String]),
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<LabelSummary, LabelError> {
    let paths = RunPaths::new(&request.run);
    let config = RunConfig::read(&request.run)?;
    let predictions = request
        .predictions
        .clone()
        .unwrap_or_else(|| paths.predictions.clone());
    let data_root = request
        .data
        .clone()
        .or_else(|| Manifest::dataset_of(&predictions));
    let source = config.dataset(data_root.as_deref(), request.data_options.as_ref());
    let mut dataset = source.open()?;
    let notes = std::mem::take(&mut dataset.warnings);
    announce(&notes);
    let out = request
        .out
        .clone()
        .unwrap_or_else(|| request.run.join(DEFAULT_FOLDER));
    let options = LabelOptions {
        predictions,
        out: out.clone(),
        sessions: request.sessions.clone(),
        cameras: request.cameras.clone(),
        skeleton_3d: request.skeleton_3d,
        style: request.style.clone(),
        shard: request.shard,
    };
    let videos = write_labelled_videos(&dataset, &options, stop, progress)?;
    Ok(LabelSummary { out, videos, notes })
}
