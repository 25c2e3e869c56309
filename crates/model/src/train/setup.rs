//! Everything a training step needs, built from a dataset and a preset: the checked rig
//! and cube as camera tensors, the preloaded training frames, the network with its
//! var-store, the losses and the running edge-length averages.

use super::sampling::{Pair, PairSampler};
use super::TrainError;
use crate::checkpoint::Checkpoint;
use crate::frames::FrameStore;
use crate::loss::{LengthAverages, LossTerms, Losses};
use crate::network::Bkind3d;
use crate::preset::Preset;
use crate::volume::cameras::CameraTensors;
use data::{Dataset, OpenOptions};
use std::path::Path;
use tch::{nn, Device, Tensor};

/// Variables with their VarStore names.
pub type NamedTensors = Vec<(String, Tensor)>;

/// Var-store sub-path of the learned edge weights (they have their own optimizer).
pub const EDGES_PATH: &str = "edges";

/// The network, data and loss state of a training run.
pub struct Setup {
    pub preset: Preset,
    pub device: Device,
    pub vs: nn::VarStore,
    pub net: Bkind3d,
    pub losses: Losses,
    pub lengths: LengthAverages,
    pub cameras: CameraTensors,
    pub frames: FrameStore,
    /// Frames between the two frames of a pair.
    pub gap: usize,
}

/// Sessions used for training: the split's training sessions, or all of them.
pub fn training_sessions(dataset: &Dataset) -> Vec<usize> {
    match &dataset.split {
        Some(split) => dataset
            .sessions
            .iter()
            .enumerate()
            .filter(|(_, s)| split.train.contains(&s.name))
            .map(|(i, _)| i)
            .collect(),
        None => (0..dataset.sessions.len()).collect(),
    }
}

/// Cameras a dataset needs for 3D keypoint discovery.
pub const MIN_VIEWS: usize = 2;

/// Opens the dataset at `data` and builds its camera tensors at `input_size` (which checks
/// every camera and that some camera sees the cube), before any frame is loaded.
pub fn open_checked(
    data: &Path,
    options: &OpenOptions,
    input_size: u32,
    device: Device,
) -> Result<(Dataset, CameraTensors), TrainError> {
    let input = |e: String| TrainError::Input(format!("dataset {}: {e}", data.display()));
    let dataset = Dataset::open_with(data, options).map_err(|e| input(e.to_string()))?;
    if dataset.rig.len() < MIN_VIEWS {
        return Err(input(format!(
            "{} camera(s); 3D keypoint discovery needs at least {MIN_VIEWS}",
            dataset.rig.len()
        )));
    }
    if let Some(other) = dataset.sessions.iter().find(|s| s.rig != dataset.rig) {
        return Err(input(format!(
            "session {} has another calibration than session {}; training needs one \
             calibration for all sessions (train on the sessions of one calibration)",
            other.name, dataset.sessions[0].name
        )));
    }
    let scene = &dataset.scene;
    let cameras = CameraTensors::from_rig(
        &dataset.rig,
        input_size,
        scene.cube_centre,
        scene.cube_side,
        device,
    )
    .map_err(|e| input(e.to_string()))?;
    Ok((dataset, cameras))
}

impl Setup {
    /// Opens and checks the dataset, preloads its training frames (`progress(done,
    /// total)` per frame set) and builds the network initialized from the preset's seed.
    pub fn new(
        data: &Path,
        options: &OpenOptions,
        preset: Preset,
        device: Device,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Setup, TrainError> {
        let size = preset.model.input_size;
        let (dataset, cameras) = open_checked(data, options, size, device)?;
        let sessions = training_sessions(&dataset);
        if sessions.is_empty() {
            return Err(TrainError::Input(format!(
                "dataset {}: the split names no training session that exists",
                data.display()
            )));
        }
        let views: Vec<usize> = (0..dataset.rig.len()).collect();
        let frames = FrameStore::load(&dataset, &sessions, &views, size, progress)?;
        let gap = preset
            .train
            .frame_gap
            .frames(dataset.scene.fps, dataset.scene.frame_gap);
        tch::manual_seed(preset.train.seed as i64);
        let vs = nn::VarStore::new(device);
        let net = Bkind3d::new(&vs.root(), &preset.model);
        let losses =
            Losses::new(&preset.loss, device).map_err(|e| TrainError::Model(e.to_string()))?;
        let lengths = LengthAverages::new(net.edge_pairs().len());
        Ok(Setup {
            preset,
            device,
            vs,
            net,
            losses,
            lengths,
            cameras,
            frames,
            gap,
        })
    }

    /// The deterministic pair sampler over the preloaded frames.
    pub fn sampler(&self) -> PairSampler {
        let counts: Vec<usize> = (0..self.frames.session_count())
            .map(|s| self.frames.frame_count(s))
            .collect();
        PairSampler::new(
            &counts,
            self.gap,
            &|s, t| self.frames.row(s, t),
            self.preset.train.seed,
            self.preset.train.batch_size,
        )
    }

    /// Trainable variables by name, split into (network, edge weights), each sorted by name.
    pub fn parameter_groups(&self) -> (NamedTensors, NamedTensors) {
        parameter_groups(&self.vs)
    }

    /// Loss terms for one batch of pairs, back-propagated into the parameters' gradients.
    pub fn forward_backward(
        &mut self,
        batch: &[Pair],
        constraints: bool,
    ) -> Result<LossTerms, TrainError> {
        let first: Vec<i64> = batch.iter().map(|p| p.first).collect();
        let second: Vec<i64> = batch.iter().map(|p| p.second).collect();
        let frames_t = self.frames.gather(&first, self.device);
        let frames_tk = self.frames.gather(&second, self.device);
        Ok(self.losses.backpropagate(
            &self.net,
            &self.cameras,
            &frames_t,
            &frames_tk,
            constraints,
            &mut self.lengths,
        ))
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

    /// Loads weights and length averages from a checkpoint.
    pub fn restore(&mut self, saved: &Checkpoint) -> Result<(), TrainError> {
        crate::checkpoint::load_weights(&mut self.vs, saved)?;
        let lengths = &saved.sidecar.length_averages;
        let pairs = self.lengths.values.len();
        if lengths.values.len() != pairs || lengths.seen.len() != pairs {
            return Err(TrainError::Model(format!(
                "{}: length averages for {} pairs, the network has {pairs}",
                saved.path.display(),
                lengths.values.len()
            )));
        }
        self.lengths = lengths.clone();
        Ok(())
    }
}

/// The trainable variables of `vs` by name, split into (network, edge weights), each
/// sorted by name: the two optimizers' groups.
pub fn parameter_groups(vs: &nn::VarStore) -> (NamedTensors, NamedTensors) {
    let mut variables: Vec<(String, Tensor)> = vs
        .variables()
        .into_iter()
        .filter(|(_, t)| t.requires_grad())
        .collect();
    variables.sort_by(|a, b| a.0.cmp(&b.0));
    variables
        .into_iter()
        .partition(|(name, _)| !is_edge_variable(name))
}

fn is_edge_variable(name: &str) -> bool {
    name == EDGES_PATH || name.starts_with(&format!("{EDGES_PATH}."))
}
