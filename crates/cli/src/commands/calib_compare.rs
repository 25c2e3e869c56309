//! `bkind3d calib compare FIRST SECOND`: how far the second calibration's cameras are from the
//! first's (an old and a new calibration of one rig, or a rig and the one training refined):
//! per camera the turn, the centre's move, and the focal length's and principal point's change.

use crate::args::parse_size;
use anyhow::Result;
use geometry::calib::{self, LoadOptions};
use geometry::compare::compare;
use std::path::PathBuf;

/// `calib compare`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The reference calibration (any format `calib info` reads).
    first: PathBuf,
    /// The calibration compared with it.
    second: PathBuf,
    /// Image size WIDTHxHEIGHT for formats that do not store it (DANNCE, Rat7M), for both.
    #[arg(long, value_parser = |s: &str| parse_size(s).map_err(|e| e.to_string()))]
    size: Option<[u32; 2]>,
    /// First map the second's world onto the first's by the similarity that best fits their
    /// common cameras' centres (for calibrations made separately, whose world frame and scale
    /// differ; needs 3 common cameras not on one line).
    #[arg(long)]
    align: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `calib compare`.
pub fn run(args: Args) -> Result<()> {
    let options = LoadOptions {
        image_size: args.size,
    };
    let first = calib::load_with(&args.first, &options)?;
    let second = calib::load_with(&args.second, &options)?;
    let comparison = compare(&first.rig, &second.rig, args.align)?;
    let units = first.unit.map_or("world units", |u| u.symbol());
    if args.json {
        let report = serde_json::json!({
            "cameras": comparison.cameras,
            "unmatched": comparison.unmatched,
            "aligned_scale": comparison.alignment.map(|a| a.scale),
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "{} against {}{}",
        args.second.display(),
        args.first.display(),
        match comparison.alignment {
            Some(a) => format!(" (aligned: its world scaled by {:.6})", a.scale),
            None => " (in the world frames as written)".into(),
        }
    );
    println!("camera      turn (deg)  centre moved ({units})  focal change  principal point (px)");
    for d in &comparison.cameras {
        println!(
            "{:<10} {:>11.3} {:>20.2} {:>12.2} % {:>21.2}",
            d.name,
            d.rotation_deg,
            d.centre_distance,
            100.0 * d.focal_change,
            d.principal_point_px
        );
    }
    if !comparison.unmatched.is_empty() {
        println!(
            "in one calibration only: {}",
            comparison.unmatched.join(", ")
        );
    }
    Ok(())
}
