//! The training loop: builds the network, optimizers and frame store for a dataset and a
//! preset, runs optimizer steps with the curriculum, logs metrics, and checkpoints so that an
//! interrupted run resumes exactly (same batches, same optimizer state, same weights).

pub mod colour;
pub mod curriculum;
pub mod disk;
pub mod inputs;
pub mod optim;
pub mod sampling;
pub mod settling;
pub mod setup;
pub mod zoom;

use crate::checkpoint::{self, CheckpointError, Sidecar, TensorFile, FORMAT_VERSION};
use crate::volume::correction::{corrected_rig, CameraChange};
use crate::ModelError;
use curriculum::Curriculum;
use data::OpenOptions;
use optim::{clip_grad_norm, Optimizer};
use preset::train::{OptimizerConfig, OptimizerKind};
use preset::Preset;
use run::{MetricsLog, RunConfig, RunData, RunPaths, StepMetrics};
use sampling::{Pair, PairSampler};
use settling::{probe_pairs, Settling};
use setup::Setup;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use tch::Tensor;

/// Why training could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A dataset that cannot train: no training session, too few cameras, sessions with
    /// different numbers of cameras.
    #[error("dataset {}: {problem}", dataset.display())]
    Unfit {
        /// The dataset folder.
        dataset: PathBuf,
        /// What keeps it from training.
        problem: String,
    },
    /// Every training session is shorter than the frame gap + 1.
    #[error(
        "no training pair: every training session is shorter than the frame gap + 1 ({frames} \
         frames)"
    )]
    NoTrainingPair {
        /// The frame gap + 1.
        frames: usize,
    },
    /// A planned total of steps below those the run has done.
    #[error(
        "{}: --steps {steps}: the run has done {done} steps already; give a total of at least {}",
        run.display(),
        (*done).max(1)
    )]
    Steps {
        /// The run folder.
        run: PathBuf,
        /// The total asked for.
        steps: u64,
        /// Steps done.
        done: u64,
    },
    /// Subject-centred volumes asked for cameras without the batch's cubes (a caller's
    /// mistake).
    #[error("subject-centred volumes need the batch's cubes")]
    NoCubes,
    /// The dataset could not be opened.
    #[error("dataset {}: {source}", dataset.display())]
    Data {
        /// The dataset folder.
        dataset: PathBuf,
        /// Why it could not be opened (boxed: a `DataError` is large).
        #[source]
        source: Box<data::DataError>,
    },
    /// The cameras of a training session cannot be used by the network (an invalid or
    /// fisheye camera, a cube no camera sees).
    #[error("dataset {}, session {session}: {source}", dataset.display())]
    Cameras {
        /// The dataset folder.
        dataset: PathBuf,
        /// The session whose calibration was refused.
        session: String,
        /// What is wrong with its cameras.
        #[source]
        source: ModelError,
    },
    /// A checkpoint could not be written or read, or does not fit the run.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A run file (`config.toml`) could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// The run's checkpoints would not fit on the disk (found before the first step).
    #[error(transparent)]
    NoSpace(#[from] files::NoSpace),
    /// The folder cannot become a new run (another's files, a run with training done).
    #[error(transparent)]
    RunFolder(#[from] run::RunFolderError),
    /// The run's `config.toml` could not be read, or written as TOML.
    #[error(transparent)]
    Run(#[from] run::RunConfigError),
    /// Training frames could not be decoded or stored.
    #[error(transparent)]
    Frames(#[from] crate::frames::BatchError),
    /// A file or folder of the run could not be read, written or created.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The refined calibration could not be written.
    #[error("{}: {source}", path.display())]
    Calibration {
        /// The calibration file.
        path: PathBuf,
        /// Why it could not be written.
        source: geometry::calib::CalibError,
    },
    /// The loss or the gradient norm became NaN or infinite.
    #[error("the loss became {value} at step {step}; lower the learning rate or check the data")]
    NonFinite {
        /// The step (1-based) whose loss or gradient was not finite.
        step: u64,
        /// The non-finite loss, or the gradient norm when the loss was finite.
        value: f64,
    },
    /// The network or the losses cannot run on this configuration or batch.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// How a call to [`Trainer::run`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// All steps done; `final.*` written.
    Finished,
    /// Stopped on request; a checkpoint of the last completed step was written.
    Interrupted,
    /// Ended before the planned total by the stopping rule (`train.settle_percent`); a
    /// checkpoint and `final.*` were written.
    Settled,
}

/// A training run in progress.
pub struct Trainer {
    setup: Setup,
    sampler: PairSampler,
    curriculum: Curriculum,
    network_optimizer: Optimizer,
    edge_optimizer: Optimizer,
    /// The camera corrections' optimizer (`train.cameras.refine`); it steps with the network's.
    camera_optimizer: Option<Optimizer>,
    step: u64,
    paths: RunPaths,
    log: MetricsLog,
    /// The stopping rule and its probe, when `train.settle_percent` > 0.
    settling: Option<(Settling, Vec<Pair>)>,
}

impl Trainer {
    /// Starts a new run in `run` (which must not hold a run already) on the dataset at
    /// `data`, opened with `options`, its frames stored under `frames_dir`; `config.toml`
    /// records libtorch's thread count at this moment (`tch::get_num_threads`), the one the
    /// run trains with. `progress(done, total)` follows the building of the frame store. A run
    /// whose checkpoints would not fit on the disk ([`Setup::disk_need`]) is refused before
    /// its folder is made.
    pub fn start(
        data: &Path,
        options: &OpenOptions,
        preset: Preset,
        device: tch::Device,
        run: &Path,
        frames_dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Trainer, TrainError> {
        let paths = RunPaths::new(run);
        let found = run::check_new_run(run)?;
        let source = RunData {
            path: data,
            options,
            scene: None,
        };
        let setup = Setup::new(&source, preset, device, frames_dir, progress)?;
        setup.disk_need(run, 0).check()?;
        let config = RunConfig {
            data: std::path::absolute(data).unwrap_or_else(|_| data.to_path_buf()),
            data_options: run::config::absolute_tracks(options),
            scene: Some(setup.scene.clone()),
            preset: setup.preset.clone(),
            threads: usize::try_from(tch::get_num_threads()).ok(),
            tracks: Some(run::tracks::track_digests(&run::tracks::tracks_folder(
                data, options,
            ))),
        };
        let started = run::folder::make_run_folder(run)
            .map_err(TrainError::from)
            .and_then(|()| {
                Ok(files::write_atomic(
                    &paths.config,
                    config.to_toml()?.as_bytes(),
                )?)
            })
            .and_then(|()| Trainer::assemble(setup, paths, 0));
        if started.is_err() {
            run::folder::undo_run_folder(run, found == run::NewRun::Fresh);
        }
        started
    }

    /// Resumes the run in `run` from its latest checkpoint (frames stored under
    /// `frames_dir`); `steps` extends or shortens the planned total (never below the steps
    /// done). A run that stopped before its first checkpoint starts again from step 0.
    pub fn resume(
        run: &Path,
        device: tch::Device,
        steps: Option<u64>,
        frames_dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Trainer, TrainError> {
        let paths = RunPaths::new(run);
        let config = RunConfig::read(run)?;
        let saved = match checkpoint::latest(&paths.checkpoints) {
            Ok(latest) => checkpoint::load(&latest)?,
            Err(CheckpointError::Missing { .. }) if !has_checkpoint_files(&paths.checkpoints) => {
                return Trainer::restart(config, paths, device, steps, frames_dir, progress);
            }
            Err(error) => return Err(error.into()),
        };
        checkpoint::check_network(&saved, &config.preset.model)?;
        let planned = steps.map(|s| (s, saved.sidecar.step));
        let mut setup = setup_of(&config, planned, run, device, frames_dir, progress)?;
        setup.restore(&saved)?;
        let step = saved.sidecar.step;
        setup.disk_need(run, step).check()?;
        let mut trainer = Trainer::assemble(setup, paths, step)?;
        let lookup = |name: &str| saved.tensors.get(name).map(Tensor::shallow_clone);
        let [network_steps, edge_steps] = saved.sidecar.optimizer_steps;
        let corrupt = |message: String| CheckpointError::Sidecar {
            path: saved.path.clone(),
            message,
        };
        trainer
            .network_optimizer
            .load_state("optimizer/network/", network_steps, &lookup)
            .map_err(corrupt)?;
        trainer
            .edge_optimizer
            .load_state("optimizer/edges/", edge_steps, &lookup)
            .map_err(corrupt)?;
        if let Some(optimizer) = &mut trainer.camera_optimizer {
            optimizer
                .load_state(CAMERA_OPTIMIZER, network_steps, &lookup)
                .map_err(corrupt)?;
        }
        Ok(trainer)
    }

    /// Starts the run of `config` again from step 0 in its own folder (it never wrote a
    /// checkpoint: it failed or was killed before the first one).
    fn restart(
        config: RunConfig,
        paths: RunPaths,
        device: tch::Device,
        steps: Option<u64>,
        frames_dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Trainer, TrainError> {
        let planned = steps.map(|s| (s, 0));
        let setup = setup_of(&config, planned, &paths.root, device, frames_dir, progress)?;
        setup.disk_need(&paths.root, 0).check()?;
        std::fs::create_dir_all(&paths.checkpoints).map_err(|source| TrainError::Io {
            path: paths.checkpoints.clone(),
            source,
        })?;
        Trainer::assemble(setup, paths, 0)
    }

    fn assemble(setup: Setup, paths: RunPaths, step: u64) -> Result<Trainer, TrainError> {
        let train = setup.preset.train.clone();
        let sampler = setup.sampler();
        if sampler.is_empty() {
            return Err(TrainError::NoTrainingPair {
                frames: setup.gap + 1,
            });
        }
        let (network, edges) = setup.parameter_groups();
        let log = MetricsLog::open(&paths.metrics, step).map_err(|source| TrainError::Io {
            path: paths.metrics.clone(),
            source,
        })?;
        Ok(Trainer {
            curriculum: Curriculum {
                constraints_after_epochs: train.constraints_after_epochs,
            },
            network_optimizer: Optimizer::new(train.optimizer.clone(), network),
            edge_optimizer: Optimizer::new(train.edge_optimizer.clone(), edges),
            camera_optimizer: setup.corrections.as_ref().map(|corrections| {
                Optimizer::new(
                    camera_optimizer_config(train.cameras.lr),
                    corrections.parameters(),
                )
            }),
            settling: (train.settle_percent > 0.0).then(|| {
                (
                    Settling::new(train.settle_percent),
                    probe_pairs(sampler.pairs()),
                )
            }),
            sampler,
            setup,
            step,
            paths,
            log,
        })
    }

    /// The scene (cube, units, frame rate, gap) the run trains in.
    pub fn scene(&self) -> &data::Scene {
        &self.setup.scene
    }

    /// The resolved preset.
    pub fn preset(&self) -> &Preset {
        &self.setup.preset
    }

    /// Steps completed.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Planned total of steps.
    pub fn total_steps(&self) -> u64 {
        self.setup.preset.train.steps
    }

    /// Training pairs and steps per epoch.
    pub fn pairs(&self) -> (usize, u64) {
        (self.sampler.len(), self.sampler.steps_per_epoch())
    }

    /// What opening the data noted (the dataset's warnings; a scene differing from the run's).
    pub fn warnings(&self) -> &[String] {
        &self.setup.warnings
    }

    /// The training frames on disk, and whether they were reused or (why) built.
    pub fn frames(&self) -> (&crate::frames::FrameStore, &crate::frames::StoreStatus) {
        (&self.setup.frames, &self.setup.frames_status)
    }

    /// The run folder's paths.
    pub fn paths(&self) -> &RunPaths {
        &self.paths
    }

    /// One optimizer step; the record is also appended to the metrics log.
    pub fn train_step(&mut self) -> Result<StepMetrics, TrainError> {
        let started = Instant::now();
        let epoch = self.sampler.epoch_of(self.step);
        let constraints = self.curriculum.constraints_on(epoch);
        tch::manual_seed(step_seed(self.setup.preset.train.seed, self.step));
        let batch = self.sampler.batch(self.step);
        self.network_optimizer.zero_grad();
        self.edge_optimizer.zero_grad();
        if let Some(optimizer) = &mut self.camera_optimizer {
            optimizer.zero_grad();
        }
        let (terms, data_seconds) = self
            .setup
            .forward_backward(&batch, self.step, constraints)?;
        let train = &self.setup.preset.train;
        let edges = self.edge_optimizer.params().filter(|_| train.clip_edges);
        let grad_norm = clip_grad_norm(
            self.network_optimizer.params().chain(edges),
            train.grad_clip,
        );
        let total = terms.total.double_value(&[]);
        if !total.is_finite() || !grad_norm.is_finite() {
            return Err(TrainError::NonFinite {
                step: self.step + 1,
                value: if total.is_finite() { grad_norm } else { total },
            });
        }
        self.network_optimizer.step();
        self.edge_optimizer.step();
        if let Some(optimizer) = &mut self.camera_optimizer {
            optimizer.step();
        }
        if let Some(floor) = train.strongest_edge_floor {
            self.setup.net.keep_every_keypoint_drawn(floor);
        }
        self.step += 1;
        let value = |t: &Tensor| t.double_value(&[]);
        let metrics = StepMetrics {
            step: self.step,
            epoch,
            total,
            recon: value(&terms.recon),
            perceptual: value(&terms.perceptual),
            pixel: value(&terms.pixel),
            separation: value(&terms.separation),
            length: value(&terms.length),
            silhouette: value(&terms.silhouette),
            forward: value(&terms.forward),
            projected_recon: value(&terms.projected_recon),
            reprojection: value(&terms.reprojection),
            consistency: value(&terms.consistency),
            grad_norm,
            data_seconds,
            constraints,
            active_edges: self.setup.active_edges(),
            seconds: started.elapsed().as_secs_f64(),
        };
        self.log.append(&metrics).map_err(|source| TrainError::Io {
            path: self.log.path().to_path_buf(),
            source,
        })?;
        Ok(metrics)
    }

    /// Runs steps until the planned total or until `stop` is set, checkpointing every
    /// `checkpoint_every` steps; at the end writes `final.*`, on a stop a checkpoint. With the
    /// stopping rule (`train.settle_percent`), a checkpoint at which it says the run settled
    /// ends it early, `final.*` written. `on_step` sees every step's record.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        on_step: &mut dyn FnMut(&StepMetrics),
    ) -> Result<RunEnd, TrainError> {
        let every = self.setup.preset.train.checkpoint_every;
        if self.step > 0
            && self
                .settling
                .as_ref()
                .is_some_and(|(s, _)| s.record.is_empty())
        {
            // A resumed run compares its first checkpoint with the weights it resumed from.
            self.observe_settling(false)?;
        }
        while self.step < self.total_steps() {
            if stop.load(Ordering::SeqCst) {
                self.save_checkpoint()?;
                return Ok(RunEnd::Interrupted);
            }
            let metrics = self.train_step()?;
            on_step(&metrics);
            if self.step.is_multiple_of(every) || self.step == self.total_steps() {
                self.save_checkpoint()?;
                let constraints = metrics.constraints;
                if self.step < self.total_steps() && self.observe_settling(constraints)? {
                    self.save_final()?;
                    return Ok(RunEnd::Settled);
                }
            }
        }
        self.save_final()?;
        Ok(RunEnd::Finished)
    }

    /// Shows the stopping rule the probe's keypoints now; whether the run has settled (never
    /// without the rule).
    fn observe_settling(&mut self, constraints: bool) -> Result<bool, TrainError> {
        let Some((settling, probe)) = &mut self.settling else {
            return Ok(false);
        };
        let keypoints = self.setup.probe_keypoints(probe)?;
        Ok(settling.observe(self.step, keypoints, constraints))
    }

    /// The stopping rule's record: each checkpoint's step and how much the probe's keypoints
    /// changed since the one before beyond an affine map, in % of their spread (empty without
    /// the rule).
    pub fn settling_record(&self) -> &[(u64, Option<f64>)] {
        self.settling
            .as_ref()
            .map_or(&[], |(settling, _)| settling.record.as_slice())
    }

    /// Writes `checkpoints/step-XXXXXX.*` and points `checkpoints/latest` at it.
    pub fn save_checkpoint(&self) -> Result<PathBuf, TrainError> {
        let stem = RunPaths::step_stem(self.step);
        let path = self.save(&self.paths.checkpoints, &stem)?;
        checkpoint::set_latest(&self.paths.checkpoints, &path)?;
        Ok(path)
    }

    /// Writes `final.*` in the run folder, and with the cameras refined the refined
    /// calibration and each camera's change.
    pub fn save_final(&self) -> Result<PathBuf, TrainError> {
        let saved = self.save(&self.paths.root, "final")?;
        if let Some(changes) = self.camera_changes() {
            let rig = corrected_rig(&self.setup.calibration, &changes);
            geometry::calib::anipose::write(&rig, &self.paths.refined_calibration).map_err(
                |source| TrainError::Calibration {
                    path: self.paths.refined_calibration.clone(),
                    source,
                },
            )?;
            let json = serde_json::to_string_pretty(&changes).map_err(|source| TrainError::Io {
                path: self.paths.camera_changes.clone(),
                source: source.into(),
            })?;
            files::write_atomic(&self.paths.camera_changes, json.as_bytes())?;
        }
        Ok(saved)
    }

    /// How far training has moved each camera (`train.cameras.refine` only), in rig order.
    pub fn camera_changes(&self) -> Option<Vec<CameraChange>> {
        self.setup.corrections.as_ref().map(|c| c.changes())
    }

    fn save(&self, dir: &Path, stem: &str) -> Result<PathBuf, TrainError> {
        let mut tensors = self.setup.weights();
        tensors.extend(self.network_optimizer.state_tensors("optimizer/network/"));
        tensors.extend(self.edge_optimizer.state_tensors("optimizer/edges/"));
        if let Some(optimizer) = &self.camera_optimizer {
            tensors.extend(optimizer.state_tensors(CAMERA_OPTIMIZER));
        }
        let sidecar = Sidecar {
            format: FORMAT_VERSION,
            step: self.step,
            seed: self.setup.preset.train.seed,
            optimizer_steps: [self.network_optimizer.steps(), self.edge_optimizer.steps()],
            length_averages: self.setup.loss_state.lengths.clone(),
            forward_averages: self.setup.loss_state.forward.clone(),
            corrected_cameras: self
                .setup
                .corrections
                .as_ref()
                .map(|c| c.names().to_vec())
                .unwrap_or_default(),
            preset: self.setup.preset.clone(),
            tensors: TensorFile {
                file: String::new(),
                bytes: 0,
                sha256: String::new(),
            },
        };
        Ok(checkpoint::save(dir, stem, &tensors, sidecar)?)
    }
}

/// Prefix of the camera optimizer's buffers in a checkpoint.
const CAMERA_OPTIMIZER: &str = "optimizer/cameras/";

/// Adam over the camera corrections at `lr` (PyTorch's defaults otherwise, no decay: the
/// prior is in the loss).
fn camera_optimizer_config(lr: f64) -> OptimizerConfig {
    OptimizerConfig {
        kind: OptimizerKind::Adam,
        lr,
        momentum: 0.0,
        weight_decay: 0.0,
        betas: [0.9, 0.999],
        eps: 1e-8,
    }
}

/// The setup of the run `config` (its data, scene and preset) in `run`, with a new planned
/// total of steps `(total, done so far)` when given.
fn setup_of(
    config: &RunConfig,
    planned: Option<(u64, u64)>,
    run: &Path,
    device: tch::Device,
    frames_dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Setup, TrainError> {
    let mut preset = config.preset.clone();
    if let Some((steps, done)) = planned {
        check_total(steps, done, run)?;
        preset.train.steps = steps;
    }
    Setup::new(
        &config.dataset(None, None),
        preset,
        device,
        frames_dir,
        progress,
    )
}

/// Checks a new planned total of steps for a run that has done `done`.
fn check_total(steps: u64, done: u64, run: &Path) -> Result<(), TrainError> {
    if steps == 0 || steps < done {
        return Err(TrainError::Steps {
            run: run.to_path_buf(),
            steps,
            done,
        });
    }
    Ok(())
}

/// True when `checkpoints` holds a checkpoint sidecar (`step-*.json`).
fn has_checkpoint_files(checkpoints: &Path) -> bool {
    std::fs::read_dir(checkpoints).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("step-") && name.ends_with(".json")
        })
    })
}

/// The libtorch seed of a step: any randomness inside the network (dropout, noise) depends
/// on (seed, step) only, not on how many steps this process has run.
fn step_seed(seed: u64, step: u64) -> i64 {
    let mixed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(step.wrapping_mul(0xD1B5_4A32_D192_ED03));
    (mixed >> 1) as i64
}
