//! Everything a training step needs, built from a dataset and a preset: every training
//! session's checked rig and the cube as camera tensors (sessions may have different
//! calibrations), the training frames, the network with its var-store, the losses, the
//! running edge-length averages and the backgrounds of the silhouette loss.

use super::inputs::{
    open_checked, open_frames, plan_pairs, session_cameras, BatchCameras, Volumes,
};
use super::sampling::{Pair, PairSampler};
use super::TrainError;
use super::{colour, zoom};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::frames::{pixels_tensor, FrameStore, StoreStatus};
use crate::loss::silhouette::maps::{FrameOrigin, PairSilhouettes, Silhouettes};
use crate::loss::{LossState, LossTerms, Losses};
use crate::network::{Bkind3d, FramePair};
use crate::tracked_cube::{TrackedCube, TrackedCubes};
use crate::volume::correction::{CameraCorrections, CAMERAS_PATH};
use data::window::Window;
use data::Scene;
use geometry::Rig;
use preset::model::CubeMode;
use preset::Preset;
use run::RunData;
use std::path::Path;
use tch::{nn, Device, Tensor};

/// Variables with their VarStore names.
pub type NamedTensors = Vec<(String, Tensor)>;

/// Var-store sub-path of the learned edge weights (they have their own optimizer).
pub const EDGES_PATH: &str = "edges";

/// Frame sets per forward pass of the stopping rule's probe.
const PROBE_BATCH: usize = 8;

/// The network, data and loss state of a training run.
pub struct Setup {
    /// The resolved preset of the run (with the planned total of steps).
    pub preset: Preset,
    /// Where the network, the frames of a step and the cameras live.
    pub device: Device,
    /// The var-store of every network variable, the edge weights under [`EDGES_PATH`].
    pub vs: nn::VarStore,
    /// The network, its variables in `vs`.
    pub net: Bkind3d,
    /// The learned corrections of the cameras, under [`CAMERAS_PATH`] of `vs`
    /// (`train.cameras.refine` only).
    pub corrections: Option<CameraCorrections>,
    /// The first training session's rig as the dataset gives it: what the corrections refine.
    pub calibration: Rig,
    /// The losses with their frozen VGG16.
    pub losses: Losses,
    /// What the losses carry between steps: each pair's running length and the
    /// forward-motion convention (checkpointed).
    pub loss_state: LossState,
    /// Where each batch's cubes and cameras come from.
    pub volumes: Volumes,
    /// The training frames on disk.
    pub frames: FrameStore,
    /// Whether the frame store was reused or (why it was) built.
    pub frames_status: StoreStatus,
    /// The backgrounds of the silhouette loss (when its weight is > 0).
    pub silhouettes: Option<Silhouettes>,
    /// Every training pair, in session order.
    pub pairs: Vec<Pair>,
    /// Frames of the recording's clock between the two frames of a pair.
    pub gap: usize,
    /// The scene (cube, units, frame rate, gap) the run trains in.
    pub scene: Scene,
    /// What opening the data noted: the dataset's own warnings, and a scene that differs
    /// from the run's.
    pub warnings: Vec<String>,
}

impl Setup {
    /// Opens and checks the dataset, opens (or builds, `progress(done, total)` per frame set)
    /// the on-disk store of its training frames under `frames_dir`, pairs the frames, and
    /// builds the network initialized from the preset's seed.
    pub fn new(
        source: &RunData,
        preset: Preset,
        device: Device,
        frames_dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Setup, TrainError> {
        let size = preset.model.input_size;
        let (mut dataset, sessions) = open_checked(source)?;
        let warnings = std::mem::take(&mut dataset.warnings);
        let views = dataset.sessions[sessions[0]].rig.len();
        crate::network::memory::check_fits(&preset.model, 2 * preset.train.batch_size, views)?;
        let volumes = match preset.model.cube {
            CubeMode::Room => {
                let (cameras, session_cameras) =
                    session_cameras(&dataset, &sessions, size, device)?;
                Volumes::Room {
                    cameras,
                    session_cameras,
                }
            }
            CubeMode::Subject => {
                Volumes::Subject(TrackedCubes::new(&dataset, &sessions, &dataset.scene)?)
            }
        };
        let gap = preset
            .train
            .frame_gap
            .frames(dataset.scene.fps, dataset.scene.frame_gap_frames());
        let planned = plan_pairs(&dataset, &sessions, gap);
        let subject = match &volumes {
            Volumes::Subject(v) => Some(v),
            Volumes::Room { .. } => None,
        };
        let stored_size = zoom::stored_size(size, preset.train.zoom_in);
        let (frames, status) = open_frames(
            &dataset,
            &sessions,
            &planned,
            gap,
            stored_size,
            subject,
            frames_dir,
            progress,
        )?;
        let pairs: Vec<Pair> = planned
            .iter()
            .enumerate()
            .flat_map(|(stored, plan)| {
                let name = &dataset.sessions[sessions[stored]].name;
                let frames = &frames;
                plan.iter().filter_map(move |&t| {
                    Some(Pair {
                        first: frames.row(name, (t, 0))?,
                        second: frames.row(name, (t, gap))?,
                        session: stored,
                        frame: t,
                    })
                })
            })
            .collect();
        let silhouettes = match (preset.loss.w_silhouette > 0.0, &volumes) {
            (false, _) => None,
            (true, Volumes::Room { .. }) => {
                let mut rows = vec![Vec::new(); sessions.len()];
                for pair in &pairs {
                    rows[pair.session].push(pair.first);
                }
                Some(Silhouettes::new(&frames, &rows)?.measuring(preset.loss.silhouette_region))
            }
            (true, Volumes::Subject(_)) => Some(
                Silhouettes::from_videos(&dataset, &sessions, size)
                    .map_err(|source| TrainError::Data {
                        dataset: dataset.root.clone(),
                        source: Box::new(source),
                    })?
                    .measuring(preset.loss.silhouette_region),
            ),
        };
        tch::manual_seed(preset.train.seed as i64);
        let vs = nn::VarStore::new(device);
        let net = Bkind3d::new(&vs.root(), &preset.model);
        let calibration = dataset.sessions[sessions[0]].rig.clone();
        let corrections = preset.train.cameras.refine.then(|| {
            CameraCorrections::new(
                &vs.root().sub(CAMERAS_PATH),
                calibration.names().iter().map(|n| n.to_string()).collect(),
                &preset.train.cameras,
                dataset.scene.cube_side,
            )
        });
        let losses = Losses::new(&preset.loss, device)?;
        let loss_state = LossState::new(net.edge_pairs().len(), preset.model.keypoints);
        Ok(Setup {
            preset,
            device,
            vs,
            net,
            corrections,
            calibration,
            losses,
            loss_state,
            volumes,
            frames,
            frames_status: status,
            silhouettes,
            pairs,
            gap,
            scene: dataset.scene.clone(),
            warnings,
        })
    }

    /// The deterministic pair sampler over the stored frames.
    pub fn sampler(&self) -> PairSampler {
        PairSampler::new(
            self.pairs.clone(),
            self.preset.train.seed,
            self.preset.train.batch_size,
        )
    }

    /// Trainable variables by name, split into (network, edge weights), each sorted by name;
    /// the camera corrections are in neither.
    pub fn parameter_groups(&self) -> (NamedTensors, NamedTensors) {
        parameter_groups(&self.vs)
    }

    /// Loss terms for one batch of pairs (of the 0-based training step `step`, which draws
    /// the colour changes), back-propagated into the parameters' gradients, and the seconds
    /// spent reading the batch's frames.
    pub fn forward_backward(
        &mut self,
        batch: &[Pair],
        step: u64,
        constraints: bool,
    ) -> Result<(LossTerms, f64), TrainError> {
        let first: Vec<i64> = batch.iter().map(|p| p.first).collect();
        let second: Vec<i64> = batch.iter().map(|p| p.second).collect();
        let reading = std::time::Instant::now();
        let mut pixels_t = self.frames.read(&first)?;
        let mut pixels_tk = self.frames.read(&second)?;
        let train = &self.preset.train;
        let size = self.preset.model.input_size;
        let zoom = zoom::factor(train.zoom_in, train.seed, step);
        let cubes = self.volumes.subject_cubes(batch, zoom)?;
        if let (true, Some(zoomed)) = (train.zoom_in > 0.0, &cubes) {
            let windows = |cubes: &[TrackedCube]| -> Vec<Vec<Window>> {
                cubes.iter().map(|c| c.windows.clone()).collect()
            };
            let stored = self.volumes.subject_cubes(batch, 1.0)?.unwrap_or_default();
            let (from, to) = (windows(&stored), windows(zoomed));
            let sizes = (self.frames.size(), size);
            pixels_t = zoom::rewindow(&pixels_t, sizes, &from, &to);
            pixels_tk = zoom::rewindow(&pixels_tk, sizes, &from, &to);
        }
        let views = [batch.len(), self.frames.views()];
        let mut frames_t = pixels_tensor(&pixels_t, views, size, self.device);
        let mut frames_tk = pixels_tensor(&pixels_tk, views, size, self.device);
        let jitter = &train.colour_jitter;
        if !jitter.is_off() {
            let changes = colour::draw(jitter, train.seed, step, batch.len());
            frames_t = colour::apply(&frames_t, &changes);
            frames_tk = colour::apply(&frames_tk, &changes);
        }
        let silhouettes = self.silhouettes.as_ref().map(|s| {
            let origins: Vec<FrameOrigin> = batch
                .iter()
                .enumerate()
                .map(|(i, p)| FrameOrigin {
                    session: p.session,
                    windows: cubes.as_ref().map(|c| c[i].windows.as_slice()),
                })
                .collect();
            PairSilhouettes {
                t: s.maps(&pixels_t, &origins, self.device),
                tk: s.maps(&pixels_tk, &origins, self.device),
            }
        });
        let data_seconds = reading.elapsed().as_secs_f64();
        let cams = corrected(
            &self.corrections,
            self.volumes
                .cameras(batch, cubes.as_deref(), size, self.device)?,
        );
        let pair = FramePair {
            t: &frames_t,
            tk: &frames_tk,
            cams_t: &cams,
            cams_tk: &cams,
        };
        let mut terms = self.losses.backpropagate(
            &self.net,
            &pair,
            silhouettes.as_ref(),
            constraints,
            zoom,
            &mut self.loss_state,
        )?;
        if let Some(corrections) = &self.corrections {
            let prior = corrections.prior();
            prior.backward();
            terms.total = &terms.total + prior.detach();
        }
        Ok((terms, data_seconds))
    }

    /// The keypoints `[P, J, 3]` (world units, evaluation mode, no autograd) of the first
    /// frame sets of `pairs`, [`PROBE_BATCH`] at a time: the probe of the stopping rule
    /// ([`crate::train::settling`]).
    pub fn probe_keypoints(&self, pairs: &[Pair]) -> Result<Tensor, TrainError> {
        let _guard = tch::no_grad_guard();
        let size = self.preset.model.input_size;
        let mut parts = Vec::new();
        for chunk in pairs.chunks(PROBE_BATCH) {
            let rows: Vec<i64> = chunk.iter().map(|p| p.first).collect();
            let pixels = self.frames.read(&rows)?;
            let frames = pixels_tensor(
                &pixels,
                [chunk.len(), self.frames.views()],
                size,
                self.device,
            );
            let cubes = self.volumes.subject_cubes(chunk, 1.0)?;
            let cams = corrected(
                &self.corrections,
                self.volumes
                    .cameras(chunk, cubes.as_deref(), size, self.device)?,
            );
            parts.push(self.net.keypoints(&frames, &cams, false).keypoints);
        }
        Ok(Tensor::cat(&parts, 0))
    }

    /// Edges whose raw weight is > 0 (the learned skeleton).
    pub fn active_edges(&self) -> usize {
        tch::no_grad(|| {
            self.net
                .raw_edge_weights()
                .gt(0.0)
                .sum(tch::Kind::Int64)
                .int64_value(&[])
        }) as usize
    }

    /// Every var-store variable (trainable or not), by name.
    pub fn weights(&self) -> Vec<(String, Tensor)> {
        let mut variables: Vec<(String, Tensor)> = self.vs.variables().into_iter().collect();
        variables.sort_by(|a, b| a.0.cmp(&b.0));
        variables
    }

    /// Loads weights, length averages and the forward convention from a checkpoint (one
    /// written before the forward loss existed starts its convention afresh).
    pub fn restore(&mut self, saved: &Checkpoint) -> Result<(), TrainError> {
        crate::checkpoint::load_weights(&mut self.vs, saved)?;
        let mismatch = |message: String| CheckpointError::Sidecar {
            path: saved.path.clone(),
            message,
        };
        let lengths = &saved.sidecar.length_averages;
        let pairs = self.loss_state.lengths.values.len();
        if lengths.values.len() != pairs || lengths.seen.len() != pairs {
            return Err(mismatch(format!(
                "length averages for {} pairs, the network has {pairs}",
                lengths.values.len()
            ))
            .into());
        }
        self.loss_state.lengths = lengths.clone();
        let forward = &saved.sidecar.forward_averages;
        let keypoints = self.loss_state.forward.values.len();
        match forward.values.len() {
            0 => {}
            n if n == keypoints => self.loss_state.forward = forward.clone(),
            n => {
                return Err(mismatch(format!(
                    "a forward-motion convention for {n} keypoints, the network has {keypoints}"
                ))
                .into())
            }
        }
        Ok(())
    }
}

/// A batch's `cameras` as the network sees them: with the learned `corrections` when there
/// are any.
fn corrected<'a>(
    corrections: &Option<CameraCorrections>,
    cameras: BatchCameras<'a>,
) -> BatchCameras<'a> {
    match corrections {
        Some(corrections) => BatchCameras::Joined(corrections.apply(&cameras)),
        None => cameras,
    }
}

/// The trainable variables of `vs` by name but the camera corrections, split into (network,
/// edge weights), each sorted by name: the two optimizers' groups.
pub fn parameter_groups(vs: &nn::VarStore) -> (NamedTensors, NamedTensors) {
    let mut variables: Vec<(String, Tensor)> = vs
        .variables()
        .into_iter()
        .filter(|(name, t)| t.requires_grad() && !is_under(name, CAMERAS_PATH))
        .collect();
    variables.sort_by(|a, b| a.0.cmp(&b.0));
    variables
        .into_iter()
        .partition(|(name, _)| !is_under(name, EDGES_PATH))
}

/// Whether the var-store name `name` is `path` or under it.
fn is_under(name: &str, path: &str) -> bool {
    name == path
        || name
            .strip_prefix(path)
            .is_some_and(|rest| rest.starts_with('.'))
}
