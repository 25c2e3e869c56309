//! Inference with a trained run: the network rebuilt from the run's resolved preset and
//! final (or latest) weights, 3D keypoints for every frame of a session from any subset of
//! the cameras, and the learned skeleton (active edges and their weights); [`dataset`] runs
//! it over every session of a dataset into a predictions folder.

pub mod dataset;
pub mod shard;

use crate::checkpoint::{self, CheckpointError};
use crate::frames::{frame_set_tensor, BatchError};
use crate::network::Bkind3d;
use crate::tracked_cube::TrackedCubes;
use crate::volume::cameras::CameraTensors;
use crate::volume::correction::{CameraCorrections, CAMERAS_PATH};
use crate::ModelError;
use data::{Dataset, OpenOptions};
use preset::model::CubeMode;
use preset::Preset;
use run::{RunConfig, RunConfigError, RunPaths};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use tch::{nn, Device, Kind, Tensor};

/// Why keypoints could not be predicted.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// The run's `config.toml` could not be read or holds no run configuration.
    #[error(transparent)]
    Run(#[from] RunConfigError),
    /// The run has no checkpoint of the step asked for.
    #[error("{}: no checkpoint of step {step} (checkpoints kept at steps: {kept})", run.display())]
    NoCheckpoint {
        /// The run folder.
        run: PathBuf,
        /// The step asked for.
        step: u64,
        /// The steps it has checkpoints of.
        kept: String,
    },
    /// The run's weights could not be read, or were written by another network.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A frame could not be decoded or has another size than its camera.
    #[error(transparent)]
    Frames(#[from] BatchError),
    /// The network cannot run on these cameras or this configuration (a camera it cannot
    /// use, a cube no camera sees, volumes beyond the available memory).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The stop flag was set (Ctrl-C) before the last batch: nothing was written.
    #[error("interrupted")]
    Interrupted,
    /// A camera name the dataset does not have.
    #[error("no camera '{name}' in the dataset (cameras: {})", cameras.join(", "))]
    UnknownCamera {
        /// The name asked for.
        name: String,
        /// The dataset's cameras.
        cameras: Vec<String>,
    },
    /// A camera named twice in the list of cameras to predict from.
    #[error("camera '{name}' is named twice in --cameras (position {position})")]
    CameraTwice {
        /// The camera.
        name: String,
        /// 1-based position of its second mention.
        position: usize,
    },
    /// Fewer than two cameras to predict from.
    #[error("3D keypoints need at least 2 cameras")]
    TooFewCameras,
    /// The network's output could not be copied out of its tensor.
    #[error("reading network output: {0}")]
    Output(#[source] tch::TchError),
    /// The predictions folder could not be written.
    #[error(transparent)]
    Predictions(#[from] predictions::PredictionsError),
    /// The dataset could not be opened.
    #[error(transparent)]
    Data(#[from] data::DataError),
    /// A merge found chunks that no shard has predicted yet.
    #[error(transparent)]
    ShardsMissing(#[from] run::shard::MissingChunks),
    /// A shard's chunk file that cannot be read, or was predicted with other weights,
    /// cameras or frames than the merge's.
    #[error("{}: {problem}", path.display())]
    ShardFile {
        /// The chunk file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// The shards folder could not be made or written.
    #[error(transparent)]
    ShardOutput(#[from] files::OutputError),
}

/// One learned edge of the skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct LearnedEdge {
    /// Keypoint indices.
    pub pair: [usize; 2],
    /// Softplus weight of the edge.
    pub weight: f64,
}

/// The keypoints of every frame of a session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionKeypoints {
    /// `[T * J]` world points, row-major (frame, then keypoint).
    pub positions: Vec<[f64; 3]>,
    /// `[T * J]` peak voxel probability of each keypoint's 3D heatmap, in (0, 1].
    pub confidence: Vec<f64>,
}

/// A trained network ready for inference.
pub struct Predictor {
    /// The run's resolved preset (the network is built from its `model` table).
    pub preset: Preset,
    /// The dataset the run was trained on.
    pub trained_on: PathBuf,
    /// How `trained_on` was opened (layout, frame steps, cube options).
    pub data_options: OpenOptions,
    /// The scene the run trained in (`None` for runs made before runs kept it).
    pub scene: Option<data::Scene>,
    /// The sidecar of the weights in use.
    pub weights: PathBuf,
    /// Steps the weights were trained for.
    pub step: u64,
    device: Device,
    net: Bkind3d,
    /// The cameras' corrections learned with the network (`train.cameras.refine`).
    corrections: Option<CameraCorrections>,
    _vs: nn::VarStore,
}

impl Predictor {
    /// Loads the run at `run`: the checkpoint of `step` when given, else `final.json` when
    /// training finished, else the latest checkpoint.
    pub fn load(run: &Path, step: Option<u64>, device: Device) -> Result<Predictor, PredictError> {
        let config = RunConfig::read(run)?;
        let paths = RunPaths::new(run);
        let weights = match step {
            None => paths.best_sidecar(),
            Some(step) => {
                let sidecar = paths.checkpoint_sidecar(step);
                if !sidecar.is_file() {
                    let kept: Vec<String> = paths
                        .checkpoint_steps()
                        .iter()
                        .map(u64::to_string)
                        .collect();
                    return Err(PredictError::NoCheckpoint {
                        run: run.to_path_buf(),
                        step,
                        kept: if kept.is_empty() {
                            "none".into()
                        } else {
                            kept.join(", ")
                        },
                    });
                }
                sidecar
            }
        };
        let saved = checkpoint::load(&weights)?;
        checkpoint::check_network(&saved, &config.preset.model)?;
        let mut vs = nn::VarStore::new(device);
        let net = Bkind3d::new(&vs.root(), &config.preset.model);
        let refinement = &config.preset.train.cameras;
        let corrections = match (refinement.refine, &config.scene) {
            (false, _) => None,
            (true, Some(scene)) => Some(CameraCorrections::new(
                &vs.root().sub(CAMERAS_PATH),
                saved.sidecar.corrected_cameras.clone(),
                refinement,
                scene.cube_side,
            )),
            (true, None) => {
                return Err(CheckpointError::Sidecar {
                    path: weights,
                    message: "the run refined its cameras but its config.toml has no scene \
                              (the cube side their shifts are measured in)"
                        .into(),
                }
                .into())
            }
        };
        checkpoint::load_weights(&mut vs, &saved)?;
        Ok(Predictor {
            preset: config.preset,
            trained_on: config.data,
            data_options: config.data_options,
            scene: config.scene,
            weights,
            step: saved.sidecar.step,
            device,
            net,
            corrections,
            _vs: vs,
        })
    }

    /// Number of keypoints J.
    pub fn keypoint_count(&self) -> usize {
        self.net.config().keypoints
    }

    /// Rig indices of the cameras named in `names` (all cameras when `None`); fewer than
    /// two or an unknown name is an error.
    pub fn views(dataset: &Dataset, names: Option<&[String]>) -> Result<Vec<usize>, PredictError> {
        let rig = &dataset.rig;
        let views: Vec<usize> = match names {
            None => (0..rig.len()).collect(),
            Some(names) => names
                .iter()
                .map(|name| {
                    rig.index_of(name)
                        .ok_or_else(|| PredictError::UnknownCamera {
                            name: name.clone(),
                            cameras: rig.names().iter().map(|n| n.to_string()).collect(),
                        })
                })
                .collect::<Result<_, _>>()?,
        };
        if let Some((i, &view)) = views
            .iter()
            .enumerate()
            .find(|(i, v)| views[..*i].contains(v))
        {
            return Err(PredictError::CameraTwice {
                name: rig.names()[view].to_string(),
                position: i + 1,
            });
        }
        if views.len() < 2 {
            return Err(PredictError::TooFewCameras);
        }
        Ok(views)
    }

    /// Keypoints of every frame of session `session` seen from cameras `views`. Frames go
    /// through the network `batch_size` at a time; `progress(frames_done)` after each batch.
    pub fn predict_session(
        &self,
        dataset: &Dataset,
        session: usize,
        views: &[usize],
        batch_size: usize,
        stop: Option<&AtomicBool>,
        progress: &mut dyn FnMut(usize),
    ) -> Result<SessionKeypoints, PredictError> {
        let count = dataset.sessions[session].frame_count;
        self.predict_frames(
            dataset,
            session,
            0..count,
            views,
            batch_size,
            stop,
            progress,
        )
    }

    /// [`Predictor::predict_session`] for the frames `frames` of the session only (batches
    /// start at `frames.start`, so that a range starting at a multiple of `batch_size` sees
    /// the same batches as the whole session).
    #[allow(clippy::too_many_arguments)]
    pub fn predict_frames(
        &self,
        dataset: &Dataset,
        session: usize,
        frames: Range<usize>,
        views: &[usize],
        batch_size: usize,
        stop: Option<&AtomicBool>,
        progress: &mut dyn FnMut(usize),
    ) -> Result<SessionKeypoints, PredictError> {
        let size = self.preset.model.input_size;
        // Each session's own calibration (recording days of one dataset may differ).
        let session_rig = &dataset.sessions[session].rig;
        let names: Vec<&str> = views
            .iter()
            .map(|&v| session_rig.cameras()[v].name.as_str())
            .collect();
        let rig = session_rig
            .subset(&names)
            .map_err(
                |geometry::UnknownCamera(name)| PredictError::UnknownCamera {
                    name,
                    cameras: session_rig.names().iter().map(|n| n.to_string()).collect(),
                },
            )?;
        let scene = &dataset.scene;
        let room = match self.preset.model.cube {
            CubeMode::Room => Some(CameraTensors::from_rig(
                &rig,
                size,
                scene.cube_centre,
                scene.cube_side,
                self.device,
            )?),
            CubeMode::Subject => None,
        };
        let subject = match self.preset.model.cube {
            CubeMode::Subject => Some(TrackedCubes::new(dataset, &[session], scene)?),
            CubeMode::Room => None,
        };
        let count = frames.end.min(dataset.sessions[session].frame_count);
        let first = frames.start.min(count);
        let mut positions = Vec::with_capacity((count - first) * self.keypoint_count());
        let mut confidence = Vec::with_capacity((count - first) * self.keypoint_count());
        for start in (first..count).step_by(batch_size.max(1)) {
            if stop.is_some_and(|flag| flag.load(Ordering::SeqCst)) {
                return Err(PredictError::Interrupted);
            }
            let end = (start + batch_size.max(1)).min(count);
            let cubes = match &subject {
                Some(tracked) => (start..end)
                    .map(|t| tracked.cube_seen_by(&rig, 0, t, 1.0))
                    .collect::<Result<Vec<_>, _>>()?,
                None => Vec::new(),
            };
            let sets = (start..end)
                .map(|t| {
                    let windows = cubes.get(t - start).map(|c| c.windows.as_slice());
                    frame_set_tensor(dataset, session, (t, 0), views, windows, size)
                })
                .collect::<Result<Vec<_>, _>>()?;
            let frames = Tensor::stack(&sets, 0)
                .to_device(self.device)
                .to_kind(Kind::Float)
                / 255.0;
            let joined;
            let cameras = match &room {
                Some(cameras) => cameras,
                None => {
                    let samples = cubes
                        .iter()
                        .map(|c| c.cameras(size, self.device))
                        .collect::<Result<Vec<_>, _>>()?;
                    joined = CameraTensors::cat(&samples.iter().collect::<Vec<_>>())?;
                    &joined
                }
            };
            let corrected;
            let cameras = match &self.corrections {
                Some(corrections) => {
                    corrected = corrections.apply(cameras);
                    &corrected
                }
                None => cameras,
            };
            let output = tch::no_grad(|| self.net.keypoints(&frames, cameras, false));
            let flat = to_vec(&output.keypoints)?;
            positions.extend(flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
            confidence.extend(to_vec(&output.confidence)?);
            progress(end - first);
        }
        Ok(SessionKeypoints {
            positions,
            confidence,
        })
    }

    /// The active edges (raw weight > 0) with their softplus weights.
    pub fn skeleton(&self) -> Vec<LearnedEdge> {
        let raw: Vec<f64> =
            Vec::try_from(self.net.raw_edge_weights().to_kind(Kind::Double)).unwrap_or_default();
        let weights: Vec<f64> =
            Vec::try_from(self.net.edge_weights().to_kind(Kind::Double)).unwrap_or_default();
        self.net
            .edge_pairs()
            .into_iter()
            .zip(raw.iter().zip(&weights))
            .filter(|(_, (raw, _))| **raw > 0.0)
            .map(|((a, b), (_, weight))| LearnedEdge {
                pair: [a, b],
                weight: *weight,
            })
            .collect()
    }
}

/// The values of a tensor of any shape, row-major.
fn to_vec(tensor: &Tensor) -> Result<Vec<f64>, PredictError> {
    Vec::try_from(tensor.to_kind(Kind::Double).flatten(0, -1)).map_err(PredictError::Output)
}
