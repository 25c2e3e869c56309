//! `bkind3d data info DIR [--layout L ...]`: what a dataset folder holds (layout, sessions,
//! cameras, frame counts, resolution, fps, ground truth) and every problem found.

use crate::args::DataArgs;
use anyhow::{bail, Result};
use data::info::inspect;
use data::OpenOptions;
use std::path::PathBuf;

/// Dataset subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print sessions, cameras, frame counts, resolution, fps, ground truth and problems.
    Info {
        /// The dataset folder.
        dir: PathBuf,
        #[command(flatten)]
        data_args: DataArgs,
        /// Fail (exit status 1) when any problem is found, warnings included.
        #[arg(long)]
        strict: bool,
    },
}

/// Runs a dataset subcommand.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info {
            dir,
            data_args,
            strict,
        } => {
            let options = data_args.apply(&OpenOptions::default());
            let report = inspect(&dir, &options);
            print!("{report}");
            if report.layout.is_none() {
                bail!("{} could not be read as a dataset", dir.display());
            }
            if strict && !report.problems.is_empty() {
                bail!("{} problems found", report.problems.len());
            }
            Ok(())
        }
    }
}
