//! The predictions folder of a run: per session an anipose pose-3d CSV and a NumPy archive
//! (the default [`Format`]s), optionally an NWB file (ndx-pose) and a DeepLabCut-3D CSV; the
//! discovered `skeleton.toml`, and a `manifest.toml` saying which run, weights, cameras,
//! sessions and formats made them. The folder is written whole under a temporary name and
//! swapped into place, so a failed or interrupted `predict` never leaves a mix of old and new
//! sessions.
//!
//! ```text
//! <session>.csv         anipose pose-3d CSV (keypoint-MoSeq's "anipose" loader reads it)
//! <session>.npz         keypoints, frames, names, skeleton, cameras, confidence
//! <session>.nwb         NWB 2 with ndx-pose (keypoint-MoSeq's "nwb" loader reads it)
//! dlc3d/<session>.csv   DeepLabCut-3D CSV (header rows scorer / bodyparts / coords)
//! skeleton.toml         the learned skeleton
//! manifest.toml
//! ```
//!
//! The DeepLabCut-3D CSVs are in their own folder because keypoint-MoSeq's anipose loader
//! reads every `.csv` below the folder it is given.
//!
//! In the pose-3d CSV, `score` is the peak voxel probability of the keypoint's 3D heatmap and
//! `ncams` the number of cameras used; `error` is NaN, because a keypoint comes from the fused
//! 3D volume, with no per-view 2D detection to measure a reprojection error against.

use crate::predict::{PredictError, Predictor};
use data::{Dataset, Session};
use pose::{KeypointArchive, LearnedSkeleton, Pose3d, PoseSequence};
use run::{RunData, RunPaths};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Frame sets per forward pass of `predict` (inference memory grows with it).
pub const BATCH: usize = 16;

/// File name of the manifest inside a predictions folder.
pub const MANIFEST: &str = "manifest.toml";
/// File name of the discovered skeleton inside a predictions folder.
pub const SKELETON: &str = "skeleton.toml";
/// Folder of the DeepLabCut-3D CSVs inside a predictions folder.
pub const DLC3D_FOLDER: &str = "dlc3d";
/// The `scorer` of the DeepLabCut-3D CSVs and of the NWB PoseEstimation.
pub const SCORER: &str = "bkind3d";

/// A per-session file `predict` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `<session>.csv`: the anipose pose-3d CSV (`score` = confidence).
    Anipose,
    /// `<session>.npz`: the keypoint archive, with confidence.
    Npz,
    /// `<session>.nwb`: NWB 2 with the ndx-pose extension.
    Nwb,
    /// `dlc3d/<session>.csv`: DeepLabCut's 3D CSV.
    Dlc3d,
}

impl Format {
    /// Every format, in the order they are listed.
    pub const ALL: [Format; 4] = [Format::Anipose, Format::Npz, Format::Nwb, Format::Dlc3d];
    /// What `predict` writes unless told otherwise (what `evaluate` and `report` read).
    pub const DEFAULT: [Format; 2] = [Format::Anipose, Format::Npz];

    /// The name on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            Format::Anipose => "anipose",
            Format::Npz => "npz",
            Format::Nwb => "nwb",
            Format::Dlc3d => "dlc3d",
        }
    }

    /// The file of `session` in this format, relative to the predictions folder.
    pub fn file(self, session: &str) -> PathBuf {
        match self {
            Format::Anipose => PathBuf::from(format!("{session}.csv")),
            Format::Npz => PathBuf::from(format!("{session}.npz")),
            Format::Nwb => PathBuf::from(format!("{session}.nwb")),
            Format::Dlc3d => Path::new(DLC3D_FOLDER).join(format!("{session}.csv")),
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Format {
    type Err = String;

    /// `anipose`, `npz`, `nwb` or `dlc3d` (any case; `dlc` and `dlc-3d` also name DLC-3D).
    fn from_str(text: &str) -> Result<Format, String> {
        match text.trim().to_lowercase().as_str() {
            "anipose" | "csv" | "pose3d" => Ok(Format::Anipose),
            "npz" => Ok(Format::Npz),
            "nwb" => Ok(Format::Nwb),
            "dlc3d" | "dlc" | "dlc-3d" | "deeplabcut" => Ok(Format::Dlc3d),
            _ => Err(format!(
                "unknown format {text:?}: expected one of anipose, npz, nwb, dlc3d"
            )),
        }
    }
}

fn default_formats() -> Vec<Format> {
    Format::DEFAULT.to_vec()
}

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
    /// Sessions predicted (one file of each of [`Manifest::formats`] each).
    pub sessions: Vec<String>,
    /// Keypoints per frame.
    pub keypoints: usize,
    /// The per-session files written (manifests written before formats were chosen: the
    /// anipose CSV and the npz).
    #[serde(default = "default_formats")]
    pub formats: Vec<Format>,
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
/// folder `out` (replacing an old one only once the new one is complete) in the file
/// `formats` asked for (at least one; repeats ignored). `progress(done, total)` counts frame
/// sets; `run` and `data` are recorded in the manifest. A set `stop` ends it before the
/// next batch with [`PredictError::Interrupted`], the old folder untouched.
#[allow(clippy::too_many_arguments)]
pub fn write_predictions_as(
    predictor: &Predictor,
    run: &Path,
    dataset: &Dataset,
    views: &[usize],
    out: &Path,
    batch_size: usize,
    formats: &[Format],
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SessionPrediction>, PredictError> {
    let formats: Vec<Format> = Format::ALL
        .into_iter()
        .filter(|f| formats.contains(f))
        .collect();
    if formats.is_empty() {
        return Err(PredictError::Input(
            "no output format: name at least one of anipose, npz, nwb, dlc3d".into(),
        ));
    }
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
    let subjects = subjects_of(dataset);
    let mut done = 0;
    let mut predictions = Vec::with_capacity(dataset.sessions.len());
    for (index, session) in dataset.sessions.iter().enumerate() {
        let keypoints =
            predictor.predict_session(dataset, index, views, batch_size, stop, &mut |n| {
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
        let folder = staged.path();
        for &format in &formats {
            let path = folder.join(format.file(&session.name));
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|source| PredictError::Io {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            match format {
                Format::Anipose => {
                    let cells = poses.positions.len();
                    let table = Pose3d {
                        poses: poses.clone(),
                        error: vec![f64::NAN; cells],
                        ncams: vec![views.len() as u32; cells],
                        score: keypoints.confidence.clone(),
                    };
                    pose::write_pose3d_csv(&path, &table)?;
                }
                Format::Npz => {
                    let archive = KeypointArchive {
                        keypoints: poses.clone(),
                        edges: edges.clone(),
                        edge_weights: weights.clone(),
                        cameras: cameras.clone(),
                    };
                    pose::npz::write_scored_keypoint_archive(
                        &path,
                        &archive,
                        &keypoints.confidence,
                    )?;
                }
                Format::Nwb => {
                    let subject = subjects
                        .get(&session.name)
                        .map_or(session.name.as_str(), String::as_str);
                    write_session_nwb(
                        &path,
                        dataset,
                        session,
                        views,
                        subject,
                        &poses,
                        &keypoints.confidence,
                        &edges,
                        &weights,
                    )?;
                }
                Format::Dlc3d => {
                    export::write_dlc3d_csv(&path, &poses, SCORER).map_err(export_error)?;
                }
            }
        }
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
        formats,
    };
    let text = toml::to_string_pretty(&manifest).map_err(PredictError::ManifestText)?;
    files::write_atomic(&staged.path().join(MANIFEST), text.as_bytes())?;
    staged.commit()?;
    Ok(predictions)
}

/// An export that failed, as a prediction error (the message names the file).
fn export_error(error: export::ExportError) -> PredictError {
    PredictError::Input(error.to_string())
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

/// Writes one session's keypoints as an NWB file: timestamps from the scene's frame rate, the
/// dataset's length unit, the session's calibrated cameras of `views`, the learned skeleton
/// and its weights, the confidence of every keypoint.
#[allow(clippy::too_many_arguments)]
fn write_session_nwb(
    path: &Path,
    dataset: &Dataset,
    session: &Session,
    views: &[usize],
    subject: &str,
    poses: &PoseSequence,
    confidence: &[f64],
    edges: &[[usize; 2]],
    weights: &[f64],
) -> Result<(), PredictError> {
    let cameras: Vec<geometry::Camera> = views
        .iter()
        .map(|&v| session.rig.cameras()[v].clone())
        .collect();
    let rig = geometry::Rig::new(cameras).map_err(|e| PredictError::Input(e.to_string()))?;
    let description = format!("session {} of {}", session.name, dataset.root.display());
    let mut input = export::NwbInput::new(
        &description,
        subject,
        poses,
        confidence,
        export::Timing::Fps(dataset.scene.fps),
    );
    input.unit = match dataset.scene.units {
        Some(unit) => unit.symbol().to_string(),
        None => "unknown (the calibration's length unit)".to_string(),
    };
    // nwbinspector and DANDI ask for the subject's sex; "U" is NWB's "unknown".
    input.sex = Some("U".into());
    input.edges = edges;
    input.edge_weights = Some(weights);
    input.rig = Some(&rig);
    input.scorer = SCORER.into();
    input.software_version = env!("CARGO_PKG_VERSION").into();
    export::write_nwb(path, &input).map_err(export_error)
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
    /// When set (by Ctrl-C), prediction stops before its next batch with
    /// [`PredictError::Interrupted`], leaving the predictions folder as it was.
    pub stop: Option<&'static AtomicBool>,
}

/// What to write for a [`PredictRun`] beyond its defaults (see [`predict_run_as`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outputs {
    /// The per-session files (default: [`Format::DEFAULT`]).
    pub formats: Vec<Format>,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            formats: Format::DEFAULT.to_vec(),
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
    let predictor = Predictor::load(&request.run, device)?;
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
    let sessions = write_predictions_as(
        &predictor,
        &request.run,
        &dataset,
        &views,
        &out,
        request.batch_size,
        &outputs.formats,
        request.stop,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_by_name_and_name_their_files() {
        for format in Format::ALL {
            assert_eq!(format.name().parse::<Format>(), Ok(format));
            assert_eq!(format.to_string(), format.name());
        }
        assert_eq!(" DLC ".parse::<Format>(), Ok(Format::Dlc3d));
        let error = "parquet".parse::<Format>().unwrap_err();
        assert!(
            error.contains("parquet") && error.contains("dlc3d"),
            "{error}"
        );
        assert_eq!(Format::Nwb.file("s01"), PathBuf::from("s01.nwb"));
        assert_eq!(
            Format::Dlc3d.file("s01"),
            Path::new("dlc3d").join("s01.csv")
        );
        assert_eq!(
            Format::Anipose.file("S9/Walking-1"),
            PathBuf::from("S9/Walking-1.csv")
        );
    }

    #[test]
    fn manifests_without_formats_read_as_the_default_ones() {
        let dir = tempfile::tempdir().unwrap();
        let old = "run = \"r\"\nweights = \"r/final.json\"\nstep = 3\ndata = \"d\"\n\
                   cameras = [\"cam_1\"]\nsessions = [\"s01\"]\nkeypoints = 4\n";
        std::fs::write(dir.path().join(MANIFEST), old).unwrap();
        let manifest = Manifest::read(dir.path()).unwrap();
        assert_eq!(manifest.formats, Format::DEFAULT);
        let text = toml::to_string_pretty(&Manifest {
            formats: vec![Format::Npz, Format::Dlc3d],
            ..manifest
        })
        .unwrap();
        assert!(
            text.contains("\"npz\"") && text.contains("\"dlc3d\""),
            "{text}"
        );
    }
}
