//! The `bkind3d` command line: argument parsing and dispatch to the library crates; the
//! modules beside `commands` hold what several commands share (arguments, progress bars,
//! signal handling, training with a progress bar).

mod args;
mod commands;
mod interrupt;
mod progress;
#[cfg(test)]
mod reference;
mod training;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Self-supervised 3D keypoint discovery from calibrated multi-view video (BKinD-3D).
#[derive(Parser)]
#[command(name = "bkind3d", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Synthetic benchmark -> train (cpu-room) -> predict -> evaluate -> report.
    Demo(commands::demo::Args),
    /// Generate a synthetic multi-view behavioural recording with exact 3D truth.
    Synth(commands::synth::Args),
    /// Find the subject in every frame without labels (where the images move).
    Locate(commands::locate::Args),
    /// Train the volumetric keypoint model on a dataset.
    Train(commands::train::Args),
    /// Predict 3D keypoints for every frame with a trained run.
    Predict(commands::predict::Args),
    /// Write the predictions of a sharded `predict --shard I/N` from its shards' chunks.
    Merge(commands::merge::Args),
    /// Score keypoints against ground truth with the paper's regression protocol.
    Evaluate(commands::evaluate::Args),
    /// Label-free quality of a run's predictions: keypoints on the subject, jitter, swaps.
    Check(commands::check::Args),
    /// Write an HTML report with plots and overlays for a run.
    Report(commands::report::Args),
    /// Write videos with the predicted keypoints and skeleton drawn (and the 3D skeleton turning).
    Label(commands::label::Args),
    /// Run a grid of variants and seeds from an experiment file, resumable, into a results table.
    Experiment(commands::experiment::Args),
    /// Measure training and inference speed, memory and GFLOP/s of presets.
    Bench(commands::bench::Args),
    /// Inspect, check and convert camera calibrations.
    #[command(subcommand)]
    Calib(commands::calib::Command),
    /// Inspect a dataset folder: sessions, cameras, frames, problems.
    #[command(subcommand)]
    Data(commands::data_info::Command),
}

fn main() -> ExitCode {
    model::process::reexecute_with_runtime_settings();
    model::process::set_allocator_thresholds();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(args) => commands::demo::run(args),
        Command::Synth(args) => commands::synth::run(args),
        Command::Locate(args) => commands::locate::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Predict(args) => commands::predict::run(args),
        Command::Merge(args) => commands::merge::run(args),
        Command::Evaluate(args) => commands::evaluate::run(args),
        Command::Check(args) => commands::check::run(args),
        Command::Report(args) => commands::report::run(args),
        Command::Label(args) => commands::label::run(args),
        Command::Experiment(args) => commands::experiment::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Calib(command) => commands::calib::run(command),
        Command::Data(command) => commands::data_info::run(command),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) if error.is::<interrupt::Interrupted>() => {
            ExitCode::from(interrupt::INTERRUPTED_STATUS)
        }
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
