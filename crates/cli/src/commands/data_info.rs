//! `bkind3d data info DIR [--layout L]`: what a dataset folder holds (layout, sessions,
//! cameras, frame counts, resolution, fps, ground truth) and every problem found.

use anyhow::{bail, Result};
use data::info::inspect;
use data::{Layout, OpenOptions};
use std::path::PathBuf;

/// Dataset subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print sessions, cameras, frame counts, resolution, fps, ground truth and problems.
    Info {
        /// The dataset folder.
        dir: PathBuf,
        /// auto, synthetic, anipose, rat7m or h36m.
        #[arg(long, default_value = "auto")]
        layout: Layout,
        /// Fail (exit status 1) when any problem is found, warnings included.
        #[arg(long)]
        strict: bool,
    },
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info {
            dir,
            layout,
            strict,
        } => {
            let options = OpenOptions {
                layout,
                ..OpenOptions::default()
            };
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
