//! `bkind3d experiment FILE.toml`: runs a grid of training variants over seeds (the
//! `experiment` crate), one after another or N at a time, resumable after a kill, into
//! `results.jsonl` and `results.md`; `bkind3d experiment table results.jsonl` remakes the
//! table from a results file alone.

use crate::args::Device;
use crate::interrupt::{stop_flag, Interrupted};
use anyhow::{bail, Context, Result};
use clap::builder::RangedU64ValueParser;
use experiment::grid::command_line;
use experiment::{Action, DatasetAction, Event, ExperimentFile, Plan, Row, State, Status};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// Arguments of `bkind3d experiment`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    /// The experiment file (TOML: name, [defaults], [[datasets]], [[variants]]; see
    /// docs/experiments.md).
    #[arg(required = true, value_name = "FILE.toml")]
    file: Option<PathBuf>,
    /// Output folder: datasets/, runs/, results.jsonl, results.md (default: runs/NAME, NAME
    /// the experiment's).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Runs at once (over the file's `jobs`; default 1).
    #[arg(long, value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    jobs: Option<usize>,
    /// Say what each dataset and run needs and the commands, and run nothing.
    #[arg(long)]
    dry_run: bool,
    /// Where the runs train and evaluate (default: those commands' own default).
    #[arg(long, value_enum)]
    device: Option<Device>,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Remake results.md from a results.jsonl alone.
    Table {
        /// The results file.
        results: PathBuf,
        /// Where to write the table (default: results.md beside the results file; `-`:
        /// standard output).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

/// Runs `bkind3d experiment`.
pub fn run(args: Args) -> Result<()> {
    if let Some(Command::Table { results, out }) = &args.command {
        return table(results, out.as_deref());
    }
    let file = args.file.as_deref().context("give the experiment file")?;
    let experiment = ExperimentFile::read(file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(&experiment.name));
    let plan = Plan::new(&experiment, file, &out, args.jobs)?;
    if args.dry_run {
        return dry_run(&plan);
    }
    let stop = stop_flag();
    let program = std::env::current_exe().context("the path of this binary")?;
    let device = args
        .device
        .and_then(|d| clap::ValueEnum::to_possible_value(&d))
        .map(|v| v.get_name().to_string());
    let options = experiment::RunnerOptions {
        program,
        device,
        commit: option_env!("BKIND3D_COMMIT").map(str::to_string),
        stop,
    };
    let bar = ProgressBar::new(plan.runs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs [{elapsed_precise}] {msg}")
            .context("progress bar template")?,
    );
    let mut running = 0usize;
    let outcome = experiment::run(&plan, &options, &mut |event| {
        report(&bar, &plan, &mut running, event)
    })?;
    bar.finish_and_clear();
    eprintln!(
        "{} of {} runs done ({} this time, {} failed); results in {}, table in {}",
        outcome.skipped + outcome.ok,
        outcome.runs,
        outcome.ok,
        outcome.failed,
        plan.results_path().display(),
        plan.table_path().display()
    );
    if outcome.stopped {
        eprintln!(
            "stopped; go on with: bkind3d experiment {} --out {}",
            file.display(),
            out.display()
        );
        return Err(Interrupted.into());
    }
    if outcome.failed > 0 {
        bail!(
            "{} of {} runs failed: their rows in {} say why",
            outcome.failed,
            outcome.runs,
            plan.results_path().display()
        );
    }
    Ok(())
}

/// Shows one event of the runner: a line per dataset and run (also where standard error is
/// not a terminal and the bar is hidden), the bar over runs.
fn report(bar: &ProgressBar, plan: &Plan, running: &mut usize, event: Event<'_>) {
    let say = |line: String| bar.suspend(|| eprintln!("{line}"));
    match event {
        Event::Planned { runs, done } => {
            bar.set_position(done as u64);
            say(format!(
                "experiment {}: {runs} runs ({done} done), {} at a time, in {}",
                plan.name,
                plan.jobs,
                plan.out.display()
            ));
        }
        Event::DatasetStarted { name, command } => say(format!("making dataset {name}: {command}")),
        Event::DatasetFinished { name, seconds } => {
            say(format!("made dataset {name} in {seconds:.1} s"))
        }
        Event::DatasetFailed { name, log } => say(format!(
            "dataset {name} could not be made: see {}",
            log.display()
        )),
        Event::RunStarted { run, action } => {
            *running += 1;
            say(format!("started {} ({})", run.label(), action.describe()));
        }
        Event::RunFinished { row } => {
            *running = running.saturating_sub(1);
            bar.inc(1);
            say(finished_line(plan, row));
        }
        Event::RunStopped { run } => {
            *running = running.saturating_sub(1);
            say(format!(
                "stopped {}; it goes on when the experiment runs again",
                run.label()
            ));
        }
    }
    bar.set_message(format!("{running} running"));
}

/// `finished V seed S in T s: test MPJPE-ms X`, or why it failed.
fn finished_line(plan: &Plan, row: &Row) -> String {
    let label = row.run.label();
    if row.status == Status::Failed {
        let log = row
            .log
            .as_ref()
            .map(|log| format!(" (log: {})", plan.out.join(log).display()))
            .unwrap_or_default();
        return format!(
            "failed {label}: {}{log}",
            row.error.as_deref().unwrap_or("failed")
        );
    }
    let wall = row
        .wall_seconds()
        .map(|s| format!(" in {s:.1} s"))
        .unwrap_or_default();
    let mpjpe = row
        .metrics
        .as_ref()
        .and_then(|m| m.test.model())
        .map(|m| format!(": test MPJPE-ms {:.2}", m.errors.mean_shift_mpjpe))
        .unwrap_or_default();
    format!("finished {label}{wall}{mpjpe}")
}

/// Prints what each dataset and run needs, with the commands.
fn dry_run(plan: &Plan) -> Result<()> {
    let state = State::read(plan)?;
    let done = state.actions.iter().filter(|a| **a == Action::Skip).count();
    println!(
        "experiment {}: {} runs ({done} done), {} at a time, in {}",
        plan.name,
        plan.runs.len(),
        plan.jobs,
        plan.out.display()
    );
    for (dataset, action) in plan.datasets.iter().zip(&state.datasets) {
        let what = match (action, dataset.synth_args()) {
            (Some(DatasetAction::Make), Some(args)) => {
                format!("make: {}", command_line("bkind3d", &args))
            }
            (None, _) => "not needed".to_string(),
            _ => "ready".to_string(),
        };
        println!(
            "dataset {} ({}): {what}",
            dataset.name,
            dataset.path.display()
        );
    }
    for (run, action) in plan.runs.iter().zip(&state.actions) {
        let dir = plan.out.join(run.relative_dir());
        let data = plan
            .dataset(&run.dataset)
            .map(|d| d.path.clone())
            .unwrap_or_default();
        let mut commands = Vec::new();
        match action {
            Action::Train => commands.push(run.train_args(&data, &dir)),
            Action::Resume => commands.push(run.resume_args(&dir)),
            Action::Evaluate | Action::Skip => {}
        }
        if *action != Action::Skip {
            commands.push(run.evaluate_args(&data, &dir));
        }
        println!("{}: {}", run.label(), action.describe());
        for args in commands {
            println!("  {}", command_line("bkind3d", &args));
        }
    }
    Ok(())
}

/// `bkind3d experiment table`: results.md from `results` alone.
fn table(results: &Path, out: Option<&Path>) -> Result<()> {
    let rows = experiment::read_rows(results)?;
    if rows.is_empty() {
        bail!("{}: no rows", results.display());
    }
    let text = experiment::markdown(&rows);
    match out {
        Some(path) if path == Path::new("-") => print!("{text}"),
        _ => {
            let path = out
                .map(Path::to_path_buf)
                .unwrap_or_else(|| files::parent_of(results).join(experiment::grid::TABLE_FILE));
            files::write_atomic(&path, text.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}
