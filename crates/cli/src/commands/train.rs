//! `bkind3d train`: resolve a preset (+ `--config` file + `--set` overrides) and train on a
//! dataset with a progress bar; `--resume RUN` continues a run exactly from its latest
//! checkpoint. Ctrl-C or SIGTERM saves a checkpoint and exits with status 130.

use crate::args::{DataArgs, Device, FrameStoreArgs};
use crate::progress;
use crate::training::train_to_end;
use anyhow::{bail, Context, Result};
use data::OpenOptions;
use model::Trainer;
use preset::{preset_names, Preset};
use std::path::PathBuf;

/// Arguments of `bkind3d train`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folder (as written by `bkind3d synth` or a supported layout).
    #[arg(long, required_unless_present = "resume")]
    data: Option<PathBuf>,
    /// Named preset: cpu-small, cpu-room, cpu-subject, cpu-small-vgg, fast, paper or smoke.
    #[arg(long, default_value = "cpu-small")]
    preset: String,
    /// TOML file merged over the preset (same tables: [model], [loss], [train]).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one preset value, e.g. --set train.steps=500 (repeatable; TOML syntax).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Run folder to create.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Run folder to continue from its latest checkpoint.
    #[arg(long, value_name = "RUN")]
    resume: Option<PathBuf>,
    /// Where to train.
    #[arg(long, value_enum, default_value_t)]
    device: Device,
    /// Total optimizer steps (overrides train.steps; with --resume, the new total).
    #[arg(long)]
    steps: Option<u64>,
    #[command(flatten)]
    data_args: DataArgs,
    #[command(flatten)]
    frame_store: FrameStoreArgs,
}

/// Runs `bkind3d train`.
pub fn run(args: Args) -> Result<()> {
    let device = args.device.resolve()?;
    let frames = args.frame_store.dir();
    let mut loading = progress::callback("storing frames", "frame sets");
    let mut trainer = match (&args.resume, &args.out, &args.data) {
        (Some(run), _, _) => {
            if args.config.is_some() || !args.overrides.is_empty() {
                bail!(
                    "--config and --set do not apply to --resume (the run keeps its config.toml)"
                );
            }
            eprintln!("resuming {}", run.display());
            Trainer::resume(run, device, args.steps, &frames, &mut loading)?
        }
        (None, Some(out), Some(data)) => {
            let mut overrides = args.overrides.clone();
            if let Some(steps) = args.steps {
                overrides.push(format!("train.steps={steps}"));
            }
            let preset = Preset::resolve(&args.preset, args.config.as_deref(), &overrides)
                .with_context(|| format!("presets: {}", preset_names().join(", ")))?;
            let options = args.data_args.apply(&OpenOptions::default());
            if preset.model.cube == preset::model::CubeMode::Subject {
                progress::locate_missing(data, &options)?;
            }
            Trainer::start(data, &options, preset, device, out, &frames, &mut loading)?
        }
        _ => bail!("give --data and --out, or --resume RUN"),
    };
    train_to_end(&mut trainer)
}
