//! WORK IN PROGRESS: `bkind3d calib info|project|convert` (replace this whole file).

/// Calibration subcommands.
#[derive(clap::Subcommand)]
pub enum Command {}

/// Runs a calibration subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {}
}
