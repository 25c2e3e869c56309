//! Everything a training step needs, built from a dataset and a preset: every training
//! session's checked rig and the cube as camera tensors (sessions may have different
//! calibrations), the training frames, the network with its var-store, the losses and the
//! running edge-length averages.

use super::sampling::{Pair, PairSampler};
use super::TrainError;
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::frames::{frame_set_tensor, FrameKey, FrameRequest, FrameStore, StoreSpec, StoreStatus};
use crate::loss::{LengthAverages, LossTerms, Losses};
use crate::network::{Bkind3d, FramePair};
use crate::preset::Preset;
use crate::volume::cameras::CameraTensors;
use data::{Dataset, OpenOptions, Scene};
use std::path::Path;
use tch::{nn, Device, Tensor};

/// Variables with their VarStore names.
pub type NamedTensors = Vec<(String, Tensor)>;

/// Var-store sub-path of the learned edge weights (they have their own optimizer).
pub const EDGES_PATH: &str = "edges";

/// The data a run trains on: the dataset folder, how to open it, and the scene the run keeps
/// (`None` for a new run: the dataset's own).
#[derive(Clone, Copy, Debug)]
pub struct TrainData<'a> {
    /// The dataset folder.
    pub path: &'a Path,
    /// How to open it.
    pub options: &'a OpenOptions,
    /// The run's scene, which replaces the one the dataset derives.
    pub scene: Option<&'a Scene>,
}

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
    /// The losses with their frozen VGG16.
    pub losses: Losses,
    /// Running average of each keypoint pair's 3D length (checkpointed).
    pub lengths: LengthAverages,
    /// Distinct camera sets of the training sessions (sessions calibrated alike share one).
    pub cameras: Vec<CameraTensors>,
    /// Index into `cameras` of each stored session.
    pub session_cameras: Vec<usize>,
    /// The training frames on disk.
    pub frames: FrameStore,
    /// Whether the frame store was reused or (why it was) built.
    pub frames_status: StoreStatus,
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

/// Puts the run's scene in place of the one `dataset` derived (a run keeps its cube), unless
/// `options` set the cube explicitly; returns a warning naming both when they differ.
pub fn keep_run_scene(dataset: &mut Dataset, run: &Scene, options: &OpenOptions) -> Option<String> {
    if dataset.scene == *run {
        return None;
    }
    let explicit = options.cube_side.is_some() || options.cube_centre.is_some();
    let describe = |s: &Scene| {
        format!(
            "cube centre {:?}, side {}, {} fps, gap {} s",
            s.cube_centre, s.cube_side, s.fps, s.frame_gap_s
        )
    };
    let warning = if explicit {
        format!(
            "{}: the cube options given ({}) replace the run's scene ({})",
            dataset.root.display(),
            describe(&dataset.scene),
            describe(run)
        )
    } else {
        let message = format!(
            "{}: the dataset's scene ({}) differs from the run's ({}); using the run's \
             (give --cube-centre / --cube-side to choose another)",
            dataset.root.display(),
            describe(&dataset.scene),
            describe(run)
        );
        dataset.scene = run.clone();
        message
    };
    Some(warning)
}

/// Per training session, the frames `t` that start a pair: those whose partner, `gap` frames
/// of the recording's own clock later, was recorded in every view (the recording may hold
/// frames the session's subsampling did not keep; the partner is read from those).
pub fn plan_pairs(dataset: &Dataset, sessions: &[usize], gap: usize) -> Vec<Vec<usize>> {
    sessions
        .iter()
        .map(|&s| {
            let session = &dataset.sessions[s];
            (0..session.frame_count)
                .filter(|&t| session.has_frame_after(t, gap))
                .collect()
        })
        .collect()
}

/// Opens (or builds) the store of every frame the pairs use, under `dir`.
fn open_frames(
    dataset: &Dataset,
    sessions: &[usize],
    planned: &[Vec<usize>],
    gap: usize,
    size: u32,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(FrameStore, StoreStatus), TrainError> {
    let views: Vec<usize> = (0..dataset.sessions[sessions[0]].rig.len()).collect();
    let requests: Vec<FrameRequest> = sessions
        .iter()
        .zip(planned)
        .map(|(&s, pairs)| FrameRequest {
            session: dataset.sessions[s].name.clone(),
            frames: pairs.iter().flat_map(|&t| [(t, 0), (t, gap)]).collect(),
        })
        .collect();
    let spec = StoreSpec {
        dir: dir.to_path_buf(),
        identity: format!(
            "{} | {size} px | views {}",
            dataset
                .root
                .canonicalize()
                .unwrap_or_else(|_| dataset.root.clone())
                .display(),
            dataset.sessions[sessions[0]].rig.names().join(",")
        ),
        fingerprint: source_fingerprint(dataset, sessions)?,
        views: views.len(),
        size,
    };
    let load = |r: usize, key: FrameKey| frame_set_tensor(dataset, sessions[r], key, &views, size);
    Ok(FrameStore::open_or_build(
        &spec, &requests, &load, progress,
    )?)
}

/// What the stored frames were decoded from: every source file of the sessions with its size
/// and modification time, the sessions' frame sizes, and the resize rule's version.
fn source_fingerprint(dataset: &Dataset, sessions: &[usize]) -> Result<String, TrainError> {
    let mut text = format!("resize rule {RESIZE_RULE}\n");
    for &s in sessions {
        let session = &dataset.sessions[s];
        let sizes: Vec<String> = session
            .rig
            .cameras()
            .iter()
            .map(|c| format!("{}x{}", c.size[0], c.size[1]))
            .collect();
        text.push_str(&format!("session {} {}\n", session.name, sizes.join(",")));
        for path in session.source_files() {
            let meta = std::fs::metadata(&path).map_err(|source| TrainError::Io {
                path: path.clone(),
                source,
            })?;
            let modified = meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos());
            text.push_str(&format!("{} {} {modified}\n", path.display(), meta.len()));
        }
    }
    Ok(crate::frames::store::short_hash(&text))
}

/// Version of the decode-and-resize rule of the stored frames (a change rebuilds stores).
const RESIZE_RULE: u32 = 1;

/// Cameras a dataset needs for 3D keypoint discovery.
pub const MIN_VIEWS: usize = 2;

/// Opens the dataset at `data` and checks that its training sessions
/// ([`Dataset::train_indices`]: the split's, or all) can train together: at least
/// [`MIN_VIEWS`] cameras, the same number in every session, and a training session. Returns
/// the dataset and the indices of its training sessions.
pub fn open_checked(
    data: &Path,
    options: &OpenOptions,
) -> Result<(Dataset, Vec<usize>), TrainError> {
    let input = |e: String| TrainError::Input(format!("dataset {}: {e}", data.display()));
    let dataset = Dataset::open_with(data, options).map_err(|source| TrainError::Data {
        dataset: data.to_path_buf(),
        source: Box::new(source),
    })?;
    let sessions = dataset.train_indices();
    let Some(&first) = sessions.first() else {
        return Err(input(
            "the split names no training session that exists".into(),
        ));
    };
    let views = dataset.sessions[first].rig.len();
    if views < MIN_VIEWS {
        return Err(input(format!(
            "{views} camera(s); 3D keypoint discovery needs at least {MIN_VIEWS}"
        )));
    }
    if let Some(&other) = sessions
        .iter()
        .find(|&&s| dataset.sessions[s].rig.len() != views)
    {
        return Err(input(format!(
            "session {} has {} cameras, session {} has {views}: the sessions of one training run \
             need the same number of cameras (choose them with the layout's options)",
            dataset.sessions[other].name,
            dataset.sessions[other].rig.len(),
            dataset.sessions[first].name
        )));
    }
    Ok((dataset, sessions))
}

/// The camera tensors of `sessions` at `input_size` with the dataset's cube (each rig
/// checked, and that some camera sees the cube): the distinct sets, and each session's index
/// into them.
pub fn session_cameras(
    dataset: &Dataset,
    sessions: &[usize],
    input_size: u32,
    device: Device,
) -> Result<(Vec<CameraTensors>, Vec<usize>), TrainError> {
    let scene = &dataset.scene;
    let mut rigs: Vec<&geometry::Rig> = Vec::new();
    let mut cameras = Vec::new();
    let mut index = Vec::with_capacity(sessions.len());
    for &s in sessions {
        let session = &dataset.sessions[s];
        if let Some(known) = rigs.iter().position(|r| **r == session.rig) {
            index.push(known);
            continue;
        }
        let tensors = CameraTensors::from_rig(
            &session.rig,
            input_size,
            scene.cube_centre,
            scene.cube_side,
            device,
        )
        .map_err(|source| TrainError::Cameras {
            dataset: dataset.root.clone(),
            session: session.name.clone(),
            source,
        })?;
        index.push(cameras.len());
        rigs.push(&session.rig);
        cameras.push(tensors);
    }
    Ok((cameras, index))
}

impl Setup {
    /// Opens and checks the dataset, opens (or builds, `progress(done, total)` per frame set)
    /// the on-disk store of its training frames under `frames_dir`, pairs the frames, and
    /// builds the network initialized from the preset's seed.
    pub fn new(
        source: &TrainData,
        preset: Preset,
        device: Device,
        frames_dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Setup, TrainError> {
        let size = preset.model.input_size;
        let options = source.options;
        let (mut dataset, sessions) = open_checked(source.path, options)?;
        let mut warnings = std::mem::take(&mut dataset.warnings);
        if let Some(scene) = source.scene {
            warnings.extend(keep_run_scene(&mut dataset, scene, options));
        }
        let views = dataset.sessions[sessions[0]].rig.len();
        crate::network::memory::check_fits(&preset.model, 2 * preset.train.batch_size, views)?;
        let (cameras, session_cameras) = session_cameras(&dataset, &sessions, size, device)?;
        let gap = preset
            .train
            .frame_gap
            .frames(dataset.scene.fps, dataset.scene.frame_gap_frames());
        let planned = plan_pairs(&dataset, &sessions, gap);
        let (frames, status) = open_frames(
            &dataset, &sessions, &planned, gap, size, frames_dir, progress,
        )?;
        let pairs = planned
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
                    })
                })
            })
            .collect();
        tch::manual_seed(preset.train.seed as i64);
        let vs = nn::VarStore::new(device);
        let net = Bkind3d::new(&vs.root(), &preset.model);
        let losses = Losses::new(&preset.loss, device)?;
        let lengths = LengthAverages::new(net.edge_pairs().len());
        Ok(Setup {
            preset,
            device,
            vs,
            net,
            losses,
            lengths,
            cameras,
            session_cameras,
            frames,
            frames_status: status,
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

    /// Trainable variables by name, split into (network, edge weights), each sorted by name.
    pub fn parameter_groups(&self) -> (NamedTensors, NamedTensors) {
        parameter_groups(&self.vs)
    }

    /// Loss terms for one batch of pairs, back-propagated into the parameters' gradients, and
    /// the seconds spent reading the batch's frames.
    pub fn forward_backward(
        &mut self,
        batch: &[Pair],
        constraints: bool,
    ) -> Result<(LossTerms, f64), TrainError> {
        let first: Vec<i64> = batch.iter().map(|p| p.first).collect();
        let second: Vec<i64> = batch.iter().map(|p| p.second).collect();
        let reading = std::time::Instant::now();
        let frames_t = self.frames.gather(&first, self.device)?;
        let frames_tk = self.frames.gather(&second, self.device)?;
        let data_seconds = reading.elapsed().as_secs_f64();
        let sets: Vec<usize> = batch
            .iter()
            .map(|p| self.session_cameras[p.session])
            .collect();
        let joined;
        let cams = if sets.iter().all(|&c| c == sets[0]) {
            &self.cameras[sets[0]]
        } else {
            let parts: Vec<&CameraTensors> = sets.iter().map(|&c| &self.cameras[c]).collect();
            joined = CameraTensors::cat(&parts)?;
            &joined
        };
        let pair = FramePair {
            t: &frames_t,
            tk: &frames_tk,
            cams_t: cams,
            cams_tk: cams,
        };
        let terms = self
            .losses
            .backpropagate(&self.net, &pair, constraints, &mut self.lengths)?;
        Ok((terms, data_seconds))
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
            return Err(CheckpointError::Sidecar {
                path: saved.path.clone(),
                message: format!(
                    "length averages for {} pairs, the network has {pairs}",
                    lengths.values.len()
                ),
            }
            .into());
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
