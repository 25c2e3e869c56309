//! Prediction over a whole dataset: the run's weights loaded, the dataset reopened as the run
//! was trained, every session's frames through the network, and the keypoints handed to the
//! predictions folder's writer (`predictions::PredictionsWriter`) in the formats asked for.

use super::{PredictError, Predictor, SessionKeypoints};
use data::Dataset;
use pose::PoseSequence;
use predictions::{
    FolderSpec, Format, Metadata, PredictionsError, PredictionsWriter, SessionInput,
    SessionPrediction, Smoothing, SubjectDetails,
};
use run::{RunData, RunPaths};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Frame sets per forward pass of `predict` (inference memory grows with it).
pub const BATCH: usize = 16;

/// Predicts every session of `dataset` from the cameras `views` and writes the predictions
/// folder `out` (replacing an old one only once the new one is complete) in the file
/// formats `outputs` asks for (at least one; repeats ignored; refused before the first frame
/// when they would not fit on the disk), the NWB files with the dataset's `metadata.toml`
/// under `outputs`' subject details and experimenter (read, and checked, before the first
/// frame, and only when NWB files are asked for).
/// `progress(done, total)` counts frame sets; `run` and the dataset's folder are recorded in
/// the manifest. A set `stop` ends it before the next batch with
/// [`PredictError::Interrupted`], the old folder untouched.
#[allow(clippy::too_many_arguments)]
pub fn write_predictions_as(
    predictor: &Predictor,
    run: &Path,
    dataset: &Dataset,
    views: &[usize],
    out: &Path,
    batch_size: usize,
    outputs: &Outputs,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SessionPrediction>, PredictError> {
    crate::network::memory::check_fits(&predictor.preset.model, batch_size, views.len())?;
    let mut network = |session: usize, progress: &mut dyn FnMut(usize)| {
        predictor.predict_session(dataset, session, views, batch_size, stop, progress)
    };
    let folder = Folder {
        predictor,
        run,
        dataset,
        views,
        out,
    };
    write_folder(&folder, outputs, &mut network, progress)
}

/// Where a predictions folder's keypoints come from, session by session: `(session index,
/// progress(frames done))` to the session's keypoints.
pub(crate) type KeypointSource<'a> =
    dyn FnMut(usize, &mut dyn FnMut(usize)) -> Result<SessionKeypoints, PredictError> + 'a;

/// What a predictions folder records and where it goes.
pub(crate) struct Folder<'a> {
    pub predictor: &'a Predictor,
    pub run: &'a Path,
    pub dataset: &'a Dataset,
    pub views: &'a [usize],
    pub out: &'a Path,
}

/// Writes the predictions folder of `folder` with every session's keypoints from `source`
/// (see [`write_predictions_as`]).
pub(crate) fn write_folder(
    folder: &Folder,
    outputs: &Outputs,
    source: &mut KeypointSource,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SessionPrediction>, PredictError> {
    let Folder {
        predictor,
        run,
        dataset,
        views,
        out,
    } = *folder;
    let skeleton = predictor.skeleton();
    // Only the NWB files record the metadata: without them, metadata.toml is not opened.
    let metadata = match outputs.formats.contains(&Format::Nwb) {
        true => {
            let names: Vec<&str> = dataset.sessions.iter().map(|s| s.name.as_str()).collect();
            Metadata::read(&dataset.root, &names)?
                .with_overrides(&outputs.subject, &outputs.experimenter)
        }
        false => Metadata::default(),
    };
    let spec = FolderSpec {
        formats: outputs.formats.clone(),
        run: run.to_path_buf(),
        weights: predictor.weights.clone(),
        step: predictor.step,
        data: dataset.root.clone(),
        cameras: views
            .iter()
            .map(|&v| dataset.rig.cameras()[v].clone())
            .collect(),
        keypoints: predictor.keypoint_count(),
        edges: skeleton.iter().map(|e| e.pair).collect(),
        edge_weights: skeleton.iter().map(|e| e.weight).collect(),
        fps: dataset.scene.fps,
        unit: dataset.scene.units.map(|unit| unit.symbol().to_string()),
        metadata,
        smoothing: outputs.smoothing,
    };
    let frames: Vec<usize> = dataset.sessions.iter().map(|s| s.frame_count).collect();
    spec.disk_need(out, &frames)
        .check()
        .map_err(|e| PredictionsError::Output(e.into()))?;
    let mut writer = PredictionsWriter::create(out, spec)?;
    let total: usize = dataset.sessions.iter().map(|s| s.frame_count).sum();
    let subjects = subjects_of(dataset);
    let mut done = 0;
    for (index, session) in dataset.sessions.iter().enumerate() {
        let keypoints = source(index, &mut |n| progress(done + n, total))?;
        done += session.frame_count;
        writer.add(SessionInput {
            session: session.name.clone(),
            frames: session.frame_count,
            positions: keypoints.positions,
            confidence: keypoints.confidence,
            cameras: views
                .iter()
                .map(|&v| session.rig.cameras()[v].clone())
                .collect(),
            subject: subjects.get(&session.name).unwrap_or(&session.name).clone(),
        })?;
    }
    Ok(writer.finish()?)
}

/// The subject of every session, from the `[subjects]` table of the dataset's `split.toml`
/// (as `bkind3d synth` writes it); empty when there is none.
fn subjects_of(dataset: &Dataset) -> BTreeMap<String, String> {
    #[derive(Deserialize)]
    struct Subjects {
        #[serde(default)]
        subjects: BTreeMap<String, String>,
    }
    std::fs::read_to_string(dataset.root.join(data::project::SPLIT))
        .ok()
        .and_then(|text| toml::from_str::<Subjects>(&text).ok())
        .map(|s| s.subjects)
        .unwrap_or_default()
}

/// A prediction run: which weights, on which data, from which cameras, into which folder.
#[derive(Clone, Debug)]
pub struct PredictRun {
    /// The run folder (`final.*`, else its latest checkpoint).
    pub run: PathBuf,
    /// Predict with the checkpoint of this step instead (`None`: the run's final weights, else
    /// its latest checkpoint).
    pub step: Option<u64>,
    /// The dataset (default: the one the run was trained on).
    pub data: Option<PathBuf>,
    /// How to open it (default: as the run was trained).
    pub data_options: Option<data::OpenOptions>,
    /// Cameras to infer from by name (default: all).
    pub cameras: Option<Vec<String>>,
    /// The predictions folder (default: `RUN/predictions`).
    pub out: Option<PathBuf>,
    /// Frame sets per forward pass.
    pub batch_size: usize,
    /// When set (by Ctrl-C), prediction stops before its next batch with
    /// [`PredictError::Interrupted`], leaving the predictions folder as it was.
    pub stop: Option<&'static AtomicBool>,
}

/// What to write for a [`PredictRun`] beyond its defaults (see [`predict_run_as`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    /// The per-session files (default: [`Format::DEFAULT`]).
    pub formats: Vec<Format>,
    /// Subject details over those of the dataset's `metadata.toml` (NWB files).
    pub subject: SubjectDetails,
    /// Experimenters in place of those of the dataset's `metadata.toml` (when not empty).
    pub experimenter: Vec<String>,
    /// How each keypoint's track is smoothed over time before it is written.
    pub smoothing: Smoothing,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            formats: Format::DEFAULT.to_vec(),
            subject: SubjectDetails::default(),
            experimenter: Vec::new(),
            smoothing: Smoothing::None,
        }
    }
}

/// What a prediction run read and wrote.
pub struct Predicted {
    /// The dataset predicted.
    pub dataset: Dataset,
    /// The weights and preset used.
    pub predictor: Predictor,
    /// Names of the cameras used.
    pub cameras: Vec<String>,
    /// The folder written.
    pub out: PathBuf,
    /// Every session's keypoints.
    pub sessions: Vec<SessionPrediction>,
    /// What opening the data noted (the dataset's warnings; a scene differing from the run's).
    pub warnings: Vec<String>,
}

impl Predicted {
    /// The keypoints by session name (what the evaluation takes).
    pub fn poses(&self) -> Vec<(String, PoseSequence)> {
        self.sessions
            .iter()
            .map(|p| (p.session.clone(), p.poses.clone()))
            .collect()
    }
}

/// What [`predict_run`] tells its caller before the first frame: the predictor (weights and
/// preset), the names of the cameras used, and what opening the data noted.
pub type Announce<'a> = dyn FnMut(&Predictor, &[String], &[String]) + 'a;

/// Loads the run's weights, opens the dataset and writes its predictions folder;
/// `announce(predictor, cameras, warnings)` is told the weights, the cameras and what opening
/// the data noted before the first frame, `progress(done, total)` counts frame sets.
pub fn predict_run(
    request: &PredictRun,
    device: tch::Device,
    announce: &mut Announce<'_>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Predicted, PredictError> {
    predict_run_as(request, &Outputs::default(), device, announce, progress)
}

/// [`predict_run`] writing the files `outputs` asks for.
pub fn predict_run_as(
    request: &PredictRun,
    outputs: &Outputs,
    device: tch::Device,
    announce: &mut Announce<'_>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Predicted, PredictError> {
    let opened = open_request(request, device, announce)?;
    let sessions = write_predictions_as(
        &opened.predictor,
        &request.run,
        &opened.dataset,
        &opened.views,
        &opened.out,
        request.batch_size,
        outputs,
        request.stop,
        progress,
    )?;
    Ok(opened.predicted(sessions))
}

/// A [`PredictRun`]'s weights, dataset and cameras, opened.
pub(crate) struct Opened {
    pub predictor: Predictor,
    pub dataset: Dataset,
    pub warnings: Vec<String>,
    /// Rig indices of the cameras used.
    pub views: Vec<usize>,
    /// Their names.
    pub cameras: Vec<String>,
    /// The predictions folder.
    pub out: PathBuf,
}

impl Opened {
    /// What was predicted, with the sessions written.
    pub fn predicted(self, sessions: Vec<SessionPrediction>) -> Predicted {
        Predicted {
            dataset: self.dataset,
            predictor: self.predictor,
            cameras: self.cameras,
            out: self.out,
            sessions,
            warnings: self.warnings,
        }
    }
}

/// Loads the weights of `request`'s run and opens its dataset and cameras, then tells
/// `announce` (see [`predict_run`]).
pub(crate) fn open_request(
    request: &PredictRun,
    device: tch::Device,
    announce: &mut Announce<'_>,
) -> Result<Opened, PredictError> {
    let predictor = Predictor::load(&request.run, request.step, device)?;
    let source = RunData {
        path: request.data.as_deref().unwrap_or(&predictor.trained_on),
        options: request
            .data_options
            .as_ref()
            .unwrap_or(&predictor.data_options),
        scene: predictor.scene.as_ref(),
    };
    let mut dataset = source.open()?;
    let warnings = std::mem::take(&mut dataset.warnings);
    let views = Predictor::views(&dataset, request.cameras.as_deref())?;
    let cameras: Vec<String> = views
        .iter()
        .map(|&v| dataset.rig.cameras()[v].name.clone())
        .collect();
    announce(&predictor, &cameras, &warnings);
    let out = request
        .out
        .clone()
        .unwrap_or_else(|| RunPaths::new(&request.run).predictions);
    Ok(Opened {
        predictor,
        dataset,
        warnings,
        views,
        cameras,
        out,
    })
}
