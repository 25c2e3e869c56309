//! `bkind3d train`: resolve a preset (+ `--config` file + `--set` overrides), train on a
//! dataset with a progress bar, checkpoint, and stop cleanly (with a checkpoint) on Ctrl-C;
//! `--resume RUN` continues a run exactly from its latest checkpoint.

use super::data_args::DataArgs;
use anyhow::{bail, Context, Result};
use data::OpenOptions;
use indicatif::{ProgressBar, ProgressStyle};
use model::preset::{preset_names, Preset};
use model::train::metrics::StepMetrics;
use model::train::{RunEnd, Trainer};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

/// Arguments of `bkind3d train`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folder (as written by `bkind3d synth` or a supported layout).
    #[arg(long, required_unless_present = "resume")]
    pub data: Option<PathBuf>,
    /// Named preset: cpu-small or paper.
    #[arg(long, default_value = "cpu-small")]
    pub preset: String,
    /// TOML file merged over the preset (same tables: [model], [loss], [train]).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one preset value, e.g. --set train.steps=500 (repeatable; TOML syntax).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Run folder to create.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Run folder to continue from its latest checkpoint.
    #[arg(long, value_name = "RUN")]
    pub resume: Option<PathBuf>,
    /// cpu, cuda, or auto (cuda when available).
    #[arg(long, default_value = "auto")]
    pub device: String,
    /// Total optimizer steps (overrides train.steps; with --resume, the new total).
    #[arg(long)]
    pub steps: Option<u64>,
    #[command(flatten)]
    pub data_args: DataArgs,
}

/// Runs `bkind3d train`.
pub fn run(args: Args) -> Result<()> {
    let device = parse_device(&args.device)?;
    let mut trainer = match (&args.resume, &args.out, &args.data) {
        (Some(run), _, _) => {
            if args.config.is_some() || !args.overrides.is_empty() {
                bail!(
                    "--config and --set do not apply to --resume (the run keeps its config.toml)"
                );
            }
            eprintln!("resuming {}", run.display());
            Trainer::resume(run, device, args.steps, &mut loading_bar())?
        }
        (None, Some(out), Some(data)) => {
            let mut overrides = args.overrides.clone();
            if let Some(steps) = args.steps {
                overrides.push(format!("train.steps={steps}"));
            }
            let preset = Preset::resolve(&args.preset, args.config.as_deref(), &overrides)
                .with_context(|| format!("presets: {}", preset_names().join(", ")))?;
            let options = args.data_args.apply(&OpenOptions::default());
            Trainer::start(data, &options, preset, device, out, &mut loading_bar())?
        }
        _ => bail!("give --data and --out, or --resume RUN"),
    };
    train(&mut trainer, device)?;
    Ok(())
}

/// Trains to the planned total with a progress bar; on Ctrl-C saves a checkpoint and
/// returns. Returns how the run ended.
pub fn train(trainer: &mut Trainer, device: tch::Device) -> Result<RunEnd> {
    let (pairs, per_epoch) = trainer.pairs();
    eprintln!(
        "{}: {} training pairs, {} steps per epoch, {:.1} MiB of preloaded frames, device {:?}",
        trainer.paths().root.display(),
        pairs,
        per_epoch,
        trainer.frame_bytes() as f64 / (1 << 20) as f64,
        device
    );
    let bar = ProgressBar::new(trainer.total_steps()).with_position(trainer.step());
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise}<{eta_precise}] {msg}",
        )
        .context("progress bar template")?,
    );
    let started = Instant::now();
    let first = trainer.step();
    let end = trainer.run(stop_flag(), &mut |m: &StepMetrics| {
        let rate = (m.step - first) as f64 / started.elapsed().as_secs_f64();
        bar.set_position(m.step);
        bar.set_message(step_summary(m, rate));
    })?;
    bar.finish();
    match end {
        RunEnd::Finished => eprintln!(
            "finished {} steps; weights in {}",
            trainer.step(),
            trainer.paths().final_sidecar().display()
        ),
        RunEnd::Interrupted => eprintln!(
            "interrupted at step {}; checkpoint saved, continue with: bkind3d train --resume {}",
            trainer.step(),
            trainer.paths().root.display()
        ),
    }
    Ok(end)
}

/// One line of loss terms and speed.
fn step_summary(m: &StepMetrics, steps_per_second: f64) -> String {
    format!(
        "loss {:.4} (recon {:.4} sep {:.4} len {:.4}) edges {} {:.2} steps/s{}",
        m.total,
        m.recon,
        m.separation,
        m.length,
        m.active_edges,
        steps_per_second,
        if m.constraints { "" } else { " [recon only]" }
    )
}

/// A progress bar for preloading frames: `progress(done, total)`.
pub fn loading_bar() -> impl FnMut(usize, usize) {
    let bar = ProgressBar::hidden();
    move |done, total| {
        if bar.is_hidden() {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_length(total as u64);
            bar.set_message("loading frames");
            if let Ok(style) = ProgressStyle::with_template("{msg} {bar:30} {pos}/{len}") {
                bar.set_style(style);
            }
        }
        bar.set_position(done as u64);
        if done == total {
            bar.finish_and_clear();
        }
    }
}

/// The process-wide stop flag, set by Ctrl-C (the handler is installed once).
pub fn stop_flag() -> &'static AtomicBool {
    static STOP: OnceLock<&'static AtomicBool> = OnceLock::new();
    STOP.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        if let Err(error) = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!(
                "\nCtrl-C: finishing this step and saving a checkpoint (Ctrl-C again to abort)"
            );
        }) {
            eprintln!("warning: Ctrl-C will not save a checkpoint ({error})");
        }
        flag
    })
}

/// `cpu`, `cuda` (the first GPU; an error when none) or `auto`.
pub fn parse_device(name: &str) -> Result<tch::Device> {
    match name {
        "cpu" => Ok(tch::Device::Cpu),
        "cuda" if tch::Cuda::is_available() => Ok(tch::Device::Cuda(0)),
        "cuda" => bail!(
            "--device cuda: no CUDA device is available (is the binary built with --features cuda?)"
        ),
        "auto" => Ok(tch::Device::cuda_if_available()),
        other => bail!("--device must be cpu, cuda or auto, not '{other}'"),
    }
}

/// The run folder given to `--run`: it must hold a `config.toml`.
pub fn check_run(run: &Path) -> Result<()> {
    if !run.join("config.toml").exists() {
        bail!("{} is not a run folder (no config.toml)", run.display());
    }
    Ok(())
}
