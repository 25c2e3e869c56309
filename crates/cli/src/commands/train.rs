//! `bkind3d train`: resolve a preset (+ `--config` file + `--set` overrides) and train on a
//! dataset with a progress bar; `--resume RUN` continues a run exactly from its latest
//! checkpoint. Ctrl-C or SIGTERM saves a checkpoint and exits with status 130. `--threads N`
//! sets libtorch's intra-op threads; the run records the count it trained with and a resume
//! uses it again unless told otherwise. The run is locked for the command's life: a second
//! `train` or `--resume` of it refuses. A run that failed before its first checkpoint is
//! started again by `train --out` with corrected options. `--preset auto` (the default) finds
//! the subject with `locate` where the dataset has no tracks yet and trains `cpu-room` or
//! `cpu-subject` by the subject's size against the room cube (`preset::auto`); the run's
//! preset records which and why.

use crate::args::{DataArgs, Device, FrameStoreArgs};
use crate::progress;
use crate::training::train_to_end;
use anyhow::{bail, Context, Result};
use data::OpenOptions;
use model::train::settling::AUTO_SETTLE_PERCENT;
use model::Trainer;
use preset::{preset_names, Preset};
use run::RunConfig;
use std::path::PathBuf;

/// Arguments of `bkind3d train`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folder (as written by `bkind3d synth` or a supported layout).
    #[arg(long, required_unless_present = "resume")]
    data: Option<PathBuf>,
    /// Named preset: auto (cpu-room or cpu-subject, by the size of the subject that `locate`
    /// finds against the room cube), cpu-small, cpu-room, cpu-subject, cpu-small-vgg, fast,
    /// paper or smoke.
    #[arg(long, default_value = preset::auto::AUTO)]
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
    /// Total optimizer steps (overrides train.steps; with --resume, the new total), or
    /// `auto`: at most train.steps, ending early once the keypoints of a probe of training
    /// frame sets change, beyond an affine map, by less than train.settle_percent (22 unless
    /// given) of their spread between checkpoints, at two checkpoints in a row.
    #[arg(long, value_parser = parse_steps)]
    steps: Option<Steps>,
    /// libtorch intra-op threads (default: libtorch's choice, one per core; with --resume,
    /// the count the run recorded). The count changes results: sums run in another order.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    threads: Option<usize>,
    /// Train on these cameras only, comma-separated (default: all). The run records them:
    /// predict, evaluate, report and label read the dataset with them too, and `predict
    /// --cameras` infers from any of the dataset's.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "C,C",
        conflicts_with = "resume"
    )]
    cameras: Option<Vec<String>>,
    #[command(flatten)]
    data_args: DataArgs,
    #[command(flatten)]
    frame_store: FrameStoreArgs,
}

/// Runs `bkind3d train`.
pub fn run(args: Args) -> Result<()> {
    // One writer per run: a second train or resume of it refuses while this one holds it.
    if let (None, Some(out)) = (&args.resume, &args.out) {
        // A file, link, pipe or device is refused before the lock, so that no lock file is
        // made beside it; what a folder holds is checked under the lock.
        files::output::check_folder_kind(out, run::folder::TRAIN)?;
    }
    let folder = args.resume.as_ref().or(args.out.as_ref());
    let _lock = folder
        .map(|f| files::OutputLock::acquire(f, run::folder::TRAIN, files::Contended::Refuse))
        .transpose()?;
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
            let config = RunConfig::read(run)?;
            let changed = tracks_changed(&config);
            if !changed.is_empty() {
                bail!(
                    "{}: the subject tracks changed since the run started ({}): a resume would \
                     train in other cubes; put the tracks back, or start a new run",
                    run.display(),
                    changed.join("; ")
                );
            }
            let recorded = config.threads;
            let threads = args.threads.or(recorded);
            set_threads(threads)?;
            eprintln!(
                "resuming {} ({})",
                run.display(),
                thread_note(threads, recorded)
            );
            let steps = match args.steps {
                Some(Steps::Auto) => bail!(
                    "--steps auto cannot be given to a resumed run: the stopping rule is set when \
                     a run starts (train.settle_percent in its config.toml); give a number of \
                     steps, or none"
                ),
                Some(Steps::Count(steps)) => Some(steps),
                None => None,
            };
            Trainer::resume(run, device, steps, &frames, &mut loading)?
        }
        (None, Some(out), Some(data)) => {
            set_threads(args.threads)?;
            let options = OpenOptions {
                cameras: args.cameras.clone(),
                ..args.data_args.apply(&OpenOptions::default())
            };
            let preset = resolve_preset(&args, data, &options, out)?;
            if preset.model.cube == preset::model::CubeMode::Subject {
                progress::locate_missing(data, &options)?;
            }
            Trainer::start(data, &options, preset, device, out, &frames, &mut loading)?
        }
        _ => bail!("give --data and --out, or --resume RUN"),
    };
    let trained = train_to_end(&mut trainer);
    let root = &trainer.paths().root;
    if trained
        .as_ref()
        .is_err_and(|e| !e.is::<crate::interrupt::Interrupted>())
        && run::check_new_run(root).is_ok()
    {
        eprintln!(
            "note: {} saved no checkpoint: `bkind3d train --out {}` with corrected options \
             starts it again",
            root.display(),
            root.display()
        );
    }
    trained
}

/// What `--steps` asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Steps {
    /// This many steps in all.
    Count(u64),
    /// At most `train.steps`, ending early by the stopping rule.
    Auto,
}

fn parse_steps(text: &str) -> Result<Steps, String> {
    if text == "auto" {
        return Ok(Steps::Auto);
    }
    match text.parse::<u64>() {
        Ok(steps) if steps > 0 => Ok(Steps::Count(steps)),
        _ => Err(format!(
            "'{text}' is neither a positive number of steps nor 'auto'"
        )),
    }
}

/// The preset `args` name, with their `--config`, `--set` and `--steps` over it; for
/// `auto`, the overrides are checked first, then the subject located where it has no track
/// yet, and the choice said in one line.
fn resolve_preset(
    args: &Args,
    data: &std::path::Path,
    options: &OpenOptions,
    out: &std::path::Path,
) -> Result<Preset> {
    let mut overrides = args.overrides.clone();
    let settle_given = overrides
        .iter()
        .any(|o| o.trim_start().starts_with("train.settle_percent"));
    match args.steps {
        Some(Steps::Count(steps)) => overrides.push(format!("train.steps={steps}")),
        Some(Steps::Auto) if !settle_given => {
            overrides.push(format!("train.settle_percent={AUTO_SETTLE_PERCENT}"))
        }
        Some(Steps::Auto) | None => {}
    }
    let resolve = |name: &str| {
        Preset::resolve(name, args.config.as_deref(), &overrides).with_context(|| {
            format!(
                "presets: {}, {}",
                preset::auto::AUTO,
                preset_names().join(", ")
            )
        })
    };
    if args.preset != preset::auto::AUTO {
        return resolve(&args.preset);
    }
    // Refuse what would fail anyway before the minutes that locating takes.
    let room = resolve(preset::auto::ROOM)?;
    run::check_new_run(out)?;
    progress::locate_missing(data, options).context(
        "--preset auto weighs the subject found by `bkind3d locate` against the room cube;          name a preset (--preset cpu-room) to train without it",
    )?;
    let scene = data::Dataset::open_with(data, options)?.scene;
    let unit = scene.units.map_or("units", |u| u.symbol());
    let choice = preset::auto::choose(scene.cube_side, scene.subject_side, unit);
    eprintln!("{}", choice.reason);
    let mut chosen = match choice.preset {
        preset::auto::ROOM => room,
        name => resolve(name)?,
    };
    chosen.choice = Some(choice.reason);
    Ok(chosen)
}

/// How the tracks of the run's dataset differ from those it recorded (empty when the same, or
/// for a run that recorded none).
pub fn tracks_changed(config: &RunConfig) -> Vec<String> {
    let Some(recorded) = &config.tracks else {
        return Vec::new();
    };
    let folder = run::tracks::tracks_folder(&config.data, &config.data_options);
    run::tracks::track_changes(recorded, &run::tracks::track_digests(&folder))
        .into_iter()
        .map(|change| format!("{}/{change}", folder.display()))
        .collect()
}

/// Sets libtorch's intra-op threads when a count is given.
fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(threads) = threads {
        let threads = i32::try_from(threads)
            .with_context(|| format!("--threads {threads}: more than libtorch can take"))?;
        tch::set_num_threads(threads);
    }
    Ok(())
}

/// How a resumed run's thread count was chosen; when it is not the recorded one, a warning
/// (the steps after the resume then differ from an uninterrupted run's).
fn thread_note(threads: Option<usize>, recorded: Option<usize>) -> String {
    match (threads, recorded) {
        (Some(threads), Some(recorded)) if threads != recorded => {
            eprintln!(
                "warning: --threads {threads} although the run trained with {recorded} threads: \
                 its steps from here will not match an uninterrupted run's"
            );
            format!("{threads} libtorch threads, as told")
        }
        (Some(threads), Some(_)) => format!("{threads} libtorch threads, as the run recorded"),
        (Some(threads), None) => {
            format!("{threads} libtorch threads, as told; the run recorded no thread count")
        }
        (None, _) => format!(
            "{} libtorch threads, libtorch's choice; the run recorded no thread count",
            tch::get_num_threads()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_a_positive_count_or_auto() {
        assert_eq!(parse_steps("auto"), Ok(Steps::Auto));
        assert_eq!(parse_steps("3000"), Ok(Steps::Count(3000)));
        for bad in ["0", "-5", "automatic", ""] {
            assert!(parse_steps(bad).is_err(), "{bad}");
        }
    }
}
