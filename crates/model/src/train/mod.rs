//! The training loop: builds the network, optimizers and frame store for a dataset and a
//! preset, runs optimizer steps with the curriculum, logs metrics, and checkpoints so that an
//! interrupted run resumes exactly (same batches, same optimizer state, same weights).

pub mod curriculum;
pub mod metrics;
pub mod optim;
pub mod run_dir;
pub mod sampling;
pub mod setup;

use crate::checkpoint::{self, CheckpointError, Sidecar, TensorFile, FORMAT_VERSION};
use crate::preset::Preset;
use curriculum::Curriculum;
use data::OpenOptions;
use metrics::{MetricsLog, StepMetrics};
use optim::{clip_grad_norm, Optimizer};
use run_dir::{RunConfig, RunPaths};
use sampling::PairSampler;
use setup::Setup;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use tch::Tensor;

/// Why training could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Preset(#[from] crate::preset::PresetError),
    #[error(transparent)]
    Frames(#[from] crate::frames::BatchError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("the loss became {value} at step {step}; lower the learning rate or check the data")]
    NonFinite { step: u64, value: f64 },
    #[error("{0}")]
    Model(String),
}

/// How a call to [`Trainer::run`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// All steps done; `final.*` written.
    Finished,
    /// Stopped on request; a checkpoint of the last completed step was written.
    Interrupted,
}

/// A training run in progress.
pub struct Trainer {
    setup: Setup,
    sampler: PairSampler,
    curriculum: Curriculum,
    network_optimizer: Optimizer,
    edge_optimizer: Optimizer,
    step: u64,
    paths: RunPaths,
    log: MetricsLog,
}

impl Trainer {
    /// Starts a new run in `run` (which must not hold a run already) on the dataset at
    /// `data`, opened with `options`.
    /// `progress(done, total)` follows the preloading of frames.
    pub fn start(
        data: &Path,
        options: &OpenOptions,
        preset: Preset,
        device: tch::Device,
        run: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Trainer, TrainError> {
        let paths = RunPaths::new(run);
        if paths.config.exists() {
            return Err(TrainError::Input(format!(
                "{} already holds a run; resume it with --resume or choose another --out",
                run.display()
            )));
        }
        let setup = Setup::new(data, options, preset, device, progress)?;
        std::fs::create_dir_all(&paths.checkpoints).map_err(|source| TrainError::Io {
            path: paths.checkpoints.clone(),
            source,
        })?;
        let config = RunConfig {
            data: data.to_path_buf(),
            data_options: options.clone(),
            preset: setup.preset.clone(),
        };
        checkpoint::write_atomic(&paths.config, config.to_toml()?.as_bytes())?;
        Trainer::assemble(setup, paths, 0)
    }

    /// Resumes the run in `run` from its latest checkpoint; `steps` extends or shortens
    /// the planned total.
    pub fn resume(
        run: &Path,
        device: tch::Device,
        steps: Option<u64>,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Trainer, TrainError> {
        let paths = RunPaths::new(run);
        let config = RunConfig::read(run)?;
        let saved = checkpoint::load(&checkpoint::latest(&paths.checkpoints)?)?;
        let mut preset = config.preset;
        if let Some(steps) = steps {
            preset.train.steps = steps;
        }
        let mut setup = Setup::new(&config.data, &config.data_options, preset, device, progress)?;
        setup.restore(&saved)?;
        let step = saved.sidecar.step;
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
        Ok(trainer)
    }

    fn assemble(setup: Setup, paths: RunPaths, step: u64) -> Result<Trainer, TrainError> {
        let train = setup.preset.train.clone();
        let sampler = setup.sampler();
        if sampler.is_empty() {
            return Err(TrainError::Input(format!(
                "no training pair: every training session is shorter than the frame gap + 1 ({} frames)",
                setup.gap + 1
            )));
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
            sampler,
            setup,
            step,
            paths,
            log,
        })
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

    /// Bytes of preloaded frames.
    pub fn frame_bytes(&self) -> usize {
        self.setup.frames.bytes()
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
        let terms = self.setup.forward_backward(&batch, constraints)?;
        let grad_norm = clip_grad_norm(
            self.network_optimizer
                .params()
                .chain(self.edge_optimizer.params()),
            self.setup.preset.train.grad_clip,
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
            grad_norm,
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
    /// `checkpoint_every` steps; at the end writes `final.*`, on a stop a checkpoint.
    /// `on_step` sees every step's record.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        on_step: &mut dyn FnMut(&StepMetrics),
    ) -> Result<RunEnd, TrainError> {
        let every = self.setup.preset.train.checkpoint_every;
        while self.step < self.total_steps() {
            if stop.load(Ordering::SeqCst) {
                self.save_checkpoint()?;
                return Ok(RunEnd::Interrupted);
            }
            let metrics = self.train_step()?;
            on_step(&metrics);
            if self.step.is_multiple_of(every) || self.step == self.total_steps() {
                self.save_checkpoint()?;
            }
        }
        self.save_final()?;
        Ok(RunEnd::Finished)
    }

    /// Writes `checkpoints/step-XXXXXX.*` and points `checkpoints/latest` at it.
    pub fn save_checkpoint(&self) -> Result<PathBuf, TrainError> {
        let stem = RunPaths::step_stem(self.step);
        let path = self.save(&self.paths.checkpoints, &stem)?;
        checkpoint::set_latest(&self.paths.checkpoints, &path)?;
        Ok(path)
    }

    /// Writes `final.*` in the run folder.
    pub fn save_final(&self) -> Result<PathBuf, TrainError> {
        self.save(&self.paths.root, "final")
    }

    fn save(&self, dir: &Path, stem: &str) -> Result<PathBuf, TrainError> {
        let mut tensors = self.setup.weights();
        tensors.extend(self.network_optimizer.state_tensors("optimizer/network/"));
        tensors.extend(self.edge_optimizer.state_tensors("optimizer/edges/"));
        let sidecar = Sidecar {
            format: FORMAT_VERSION,
            step: self.step,
            seed: self.setup.preset.train.seed,
            optimizer_steps: [self.network_optimizer.steps(), self.edge_optimizer.steps()],
            length_averages: self.setup.lengths.clone(),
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

/// The libtorch seed of a step: any randomness inside the network (dropout, noise) depends
/// on (seed, step) only, not on how many steps this process has run.
fn step_seed(seed: u64, step: u64) -> i64 {
    let mixed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(step.wrapping_mul(0xD1B5_4A32_D192_ED03));
    (mixed >> 1) as i64
}
