//! The predictions folder of a run: per session an anipose pose-3d CSV and a NumPy archive,
//! the discovered `skeleton.toml`, and a `manifest.toml` saying which run, weights, cameras
//! and sessions made them. The folder is written whole under a temporary name and swapped into
//! place, so a failed or interrupted `predict` never leaves a mix of old and new sessions.
//!
//! In the pose-3d CSV, `score` is the peak voxel probability of the keypoint's 3D heatmap and
//! `ncams` the number of cameras used; `error` is NaN, because a keypoint comes from the fused
//! 3D volume, with no per-view 2D detection to measure a reprojection error against.

use crate::predict::{PredictError, Predictor};
use data::Dataset;
use pose::{KeypointArchive, LearnedSkeleton, Pose3d, PoseSequence};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Frame sets per forward pass of `predict` (inference memory grows with it).
pub const BATCH: usize = 16;

/// File name of the manifest inside a predictions folder.
pub const MANIFEST: &str = "manifest.toml";
/// File name of the discovered skeleton inside a predictions folder.
pub const SKELETON: &str = "skeleton.toml";

/// What made a predictions folder (`manifest.toml`); `evaluate` and `report` check it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The run folder whose weights predicted.
    pub run: PathBuf,
    /// The weights' sidecar file.
    pub weights: PathBuf,
    /// Training steps of those weights.
    pub step: u64,
    /// The dataset predicted.
    pub data: PathBuf,
    /// Cameras the keypoints were inferred from, in rig order.
    pub cameras: Vec<String>,
    /// Sessions predicted (one `<session>.csv` and `<session>.npz` each).
    pub sessions: Vec<String>,
    /// Keypoints per frame.
    pub keypoints: usize,
}

impl Manifest {
    /// Reads `manifest.toml` of the predictions folder `folder`.
    pub fn read(folder: &Path) -> Result<Manifest, PredictError> {
        let path = folder.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|source| PredictError::Io {
            path: path.clone(),
            source,
        })?;
        toml::from_str(&text).map_err(|source| PredictError::Manifest { path, source })
    }
}

/// The predictions of one session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionPrediction {
    /// Session name.
    pub session: String,
    /// Keypoints of every frame (`kp00`, `kp01`, ...), world units.
    pub poses: PoseSequence,
    /// `[T * J]` peak voxel probability per keypoint.
    pub confidence: Vec<f64>,
}

/// Predicts every session of `dataset` from the cameras `views` and writes the predictions
/// folder `out` (replacing an old one only once the new one is complete). `progress(done,
/// total)` counts frame sets; `run` and `data` are recorded in the manifest.
pub fn write_predictions(
    predictor: &Predictor,
    run: &Path,
    dataset: &Dataset,
    views: &[usize],
    out: &Path,
    batch_size: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SessionPrediction>, PredictError> {
    crate::network::memory::check_fits(&predictor.preset.model, batch_size, views.len())?;
    let staged = files::StagedDir::new(out)?;
    let names = PoseSequence::keypoint_names(predictor.keypoint_count());
    let cameras: Vec<geometry::Camera> = views
        .iter()
        .map(|&v| dataset.rig.cameras()[v].clone())
        .collect();
    let skeleton = predictor.skeleton();
    let edges: Vec<[usize; 2]> = skeleton.iter().map(|e| e.pair).collect();
    let weights: Vec<f64> = skeleton.iter().map(|e| e.weight).collect();
    let total: usize = dataset.sessions.iter().map(|s| s.frame_count).sum();
    let mut done = 0;
    let mut predictions = Vec::with_capacity(dataset.sessions.len());
    for (index, session) in dataset.sessions.iter().enumerate() {
        let keypoints = predictor.predict_session(dataset, index, views, batch_size, &mut |n| {
            progress(done + n, total)
        })?;
        done += session.frame_count;
        let poses = PoseSequence::new(
            names.clone(),
            (0..session.frame_count).collect(),
            keypoints.positions,
        )
        .map_err(|source| PredictError::Poses {
            what: format!("session {}", session.name),
            source,
        })?;
        let cells = poses.positions.len();
        let table = Pose3d {
            poses: poses.clone(),
            error: vec![f64::NAN; cells],
            ncams: vec![views.len() as u32; cells],
            score: keypoints.confidence.clone(),
        };
        let folder = staged.path();
        pose::write_pose3d_csv(&folder.join(format!("{}.csv", session.name)), &table)?;
        let archive = KeypointArchive {
            keypoints: poses.clone(),
            edges: edges.clone(),
            edge_weights: weights.clone(),
            cameras: cameras.clone(),
        };
        pose::write_keypoint_archive(&folder.join(format!("{}.npz", session.name)), &archive)?;
        predictions.push(SessionPrediction {
            session: session.name.clone(),
            poses,
            confidence: keypoints.confidence,
        });
    }
    let pooled: Vec<[f64; 3]> = predictions
        .iter()
        .flat_map(|p| p.poses.positions.iter().copied())
        .collect();
    let frames = pooled.len() / names.len();
    let pooled = PoseSequence::new(names, (0..frames).collect(), pooled).map_err(|source| {
        PredictError::Poses {
            what: "pooled keypoints".into(),
            source,
        }
    })?;
    let learned = LearnedSkeleton::measure(&pooled, &edges, &weights)
        .ok_or_else(|| PredictError::Input("skeleton: edge indices out of range".into()))?;
    pose::write_skeleton(&staged.path().join(SKELETON), &learned)?;
    let manifest = Manifest {
        run: run.to_path_buf(),
        weights: predictor.weights.clone(),
        step: predictor.step,
        data: dataset.root.clone(),
        cameras: cameras.iter().map(|c| c.name.clone()).collect(),
        sessions: predictions.iter().map(|p| p.session.clone()).collect(),
        keypoints: predictor.keypoint_count(),
    };
    let text = toml::to_string_pretty(&manifest).map_err(PredictError::ManifestText)?;
    files::write_atomic(&staged.path().join(MANIFEST), text.as_bytes())?;
    staged.commit()?;
    Ok(predictions)
}

/// A prediction run: which weights, on which data, from which cameras, into which folder.
#[derive(Clone, Debug)]
pub struct PredictRun {
    /// The run folder (`final.*`, else its latest checkpoint).
    pub run: PathBuf,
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
    let predictor = Predictor::load(&request.run, device)?;
    let data = request
        .data
        .clone()
        .unwrap_or_else(|| predictor.trained_on.clone());
    let options = request
        .data_options
        .clone()
        .unwrap_or_else(|| predictor.data_options.clone());
    let mut dataset = Dataset::open_with(&data, &options)?;
    let mut warnings = std::mem::take(&mut dataset.warnings);
    if let Some(scene) = &predictor.scene {
        warnings.extend(crate::train::setup::keep_run_scene(
            &mut dataset,
            scene,
            &options,
        ));
    }
    let views = Predictor::views(&dataset, request.cameras.as_deref())?;
    let cameras: Vec<String> = views
        .iter()
        .map(|&v| dataset.rig.cameras()[v].name.clone())
        .collect();
    announce(&predictor, &cameras, &warnings);
    let out = request
        .out
        .clone()
        .unwrap_or_else(|| crate::RunPaths::new(&request.run).predictions);
    let sessions = write_predictions(
        &predictor,
        &request.run,
        &dataset,
        &views,
        &out,
        request.batch_size,
        progress,
    )?;
    Ok(Predicted {
        dataset,
        predictor,
        cameras,
        out,
        sessions,
        warnings,
    })
}
