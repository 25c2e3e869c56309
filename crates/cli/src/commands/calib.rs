//! `bkind3d calib info|project|convert|compare|check|refine`: inspect a rig's calibration (any
//! format `geometry::calib::load` reads), convert it to an anipose calibration.toml, compare
//! two calibrations of a rig (`calib_compare`), and check a dataset's cameras against each
//! other on its own videos (`calib_check`) and re-pose them to agree (`calib_refine`).

use crate::args::parse_size;
use anyhow::Result;
use geometry::calib::inspect::{
    project_points, projections_csv, read_points_csv, CalibrationSummary,
};
use geometry::calib::{self, anipose, Calibration, LoadOptions};
use std::path::PathBuf;

/// Calibration subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print every camera: name, image size, fx, fy, cx, cy, distortion, centre (world units).
    Info {
        #[command(flatten)]
        source: Source,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Project 3D points into every camera (distorted pixels; null when behind the camera).
    Project {
        #[command(flatten)]
        source: Source,
        /// CSV file with a header naming columns x, y, z (world units of the calibration).
        #[arg(long)]
        points: PathBuf,
        /// Print JSON instead of CSV.
        #[arg(long)]
        json: bool,
    },
    /// Write any readable calibration as an anipose calibration.toml.
    Convert {
        #[command(flatten)]
        source: Source,
        /// The anipose calibration.toml to write.
        output: PathBuf,
    },
    /// How far a second calibration's cameras are from the first's: turn, centre move,
    /// focal length and principal point, per camera.
    Compare(crate::commands::calib_compare::Args),
    /// Check a dataset's cameras against each other without labels: each view's subject
    /// centre against the other views' triangulation; names the cameras that are off.
    Check(crate::commands::calib_check::Args),
    /// Re-pose every camera but the first to agree with the others on the dataset's own
    /// videos, without labels, and write the rig as an anipose calibration.toml.
    Refine(crate::commands::calib_refine::Args),
}

/// The calibration file to read.
#[derive(clap::Args)]
pub struct Source {
    /// Calibration file: anipose / Pose2Sim .toml, DANNCE *dannce.mat, Rat7M mocap-*.mat.
    file: PathBuf,
    /// Image size WIDTHxHEIGHT for formats that do not store it (DANNCE, Rat7M).
    #[arg(long, value_parser = |s: &str| parse_size(s).map_err(|e| e.to_string()))]
    size: Option<[u32; 2]>,
}

impl Source {
    fn load(&self) -> Result<Calibration> {
        let options = LoadOptions {
            image_size: self.size,
        };
        Ok(calib::load_with(&self.file, &options)?)
    }
}

/// Runs a calibration subcommand.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info { source, json } => {
            let summary = CalibrationSummary::of(&source.load()?, &source.file);
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print!("{summary}");
            }
        }
        Command::Project {
            source,
            points,
            json,
        } => {
            let calibration = source.load()?;
            let projections = project_points(&calibration, &read_points_csv(&points)?);
            if json {
                let report = serde_json::json!({
                    "cameras": calibration.rig.names(),
                    "points": projections,
                });
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", projections_csv(&projections));
            }
        }
        Command::Compare(args) => crate::commands::calib_compare::run(args)?,
        Command::Check(args) => crate::commands::calib_check::run(args)?,
        Command::Refine(args) => crate::commands::calib_refine::run(args)?,
        Command::Convert { source, output } => {
            let calibration = source.load()?;
            anipose::write(&calibration.rig, &output)?;
            let unit = calibration
                .unit
                .map_or("not stated by the format", |u| u.plural());
            eprintln!(
                "wrote {} cameras ({} calibration, world unit {unit}) to {}",
                calibration.rig.len(),
                calibration.format,
                output.display()
            );
            if calibration.unit.is_some() {
                eprintln!(
                    "note: {} is in {unit}; anipose calibration.toml does not record units, the values are unchanged",
                    source.file.display()
                );
            }
        }
    }
    Ok(())
}
