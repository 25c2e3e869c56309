//! `bkind3d calib refine --data DIR --out CALIB.toml`: the cameras that `calib check` finds
//! off, re-posed to agree with the others on the dataset's own videos, without labels. The
//! localiser's subject centre in every view of frames spread over the sessions are the
//! correspondences; each camera found off gets a new rotation and position against the
//! points the others triangulate (`geometry::refine`; the others stay, and fix the gauge),
//! and the rig is written as an anipose calibration. Prints `calib check`'s residuals before
//! and after and what moved (degrees, world units). Re-posing every camera would let the
//! whole rig drift to fit the scatter of one point per frame (measured: 10-14 degrees on the
//! synthetic benchmark), so only cameras found off move. Even so one centre per frame makes
//! the rig agree with itself without pinning a camera's true pose: on the benchmark a camera
//! turned by 1 degree and moved 20 mm ends 3.4 degrees and 46 mm from its true pose, its
//! offset gone all the same; the command says so.

use crate::commands::calib_check::{limits, parse_pixels, table, Observe, MIN_OFFSET_PX};
use anyhow::{bail, Result};
use geometry::refine::{refine_poses, FrameObservations, RefineOptions};
use geometry::units::centre_spread;
use locate::residuals::{check_rig, trusted_centre, Observations};
use locate::LocateOptions;
use std::path::PathBuf;

/// Arguments of `bkind3d calib refine`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    observe: Observe,
    /// The anipose calibration.toml to write (a new file: nothing is overwritten).
    #[arg(long, value_name = "CALIB.toml")]
    out: PathBuf,
    /// Smallest constant offset, pixels, that makes a camera off (as `calib check`'s).
    #[arg(long, value_name = "PX", default_value_t = MIN_OFFSET_PX, value_parser = parse_pixels, allow_hyphen_values = true)]
    min_offset: f64,
}

/// Runs `bkind3d calib refine`.
pub fn run(args: Args) -> Result<()> {
    if args.out.symlink_metadata().is_ok() {
        bail!(
            "{}: already exists; give a new file for the refined calibration (nothing is \
             overwritten)",
            args.out.display()
        );
    }
    let locate = LocateOptions::default();
    let (dataset, sessions) = args.observe.observe(&locate)?;
    if let Some(other) = dataset.sessions.iter().find(|s| s.rig != dataset.rig) {
        bail!(
            "{}: session {} has another calibration than the first session's: refine each \
             rig alone (a dataset of its sessions)",
            args.observe.data.display(),
            other.name
        );
    }
    let frames: Vec<FrameObservations> = sessions.iter().flat_map(correspondences).collect();
    let seen = frames
        .iter()
        .filter(|f| f.iter().flatten().count() >= 3)
        .count();
    if seen < 10 {
        bail!(
            "{}: the subject was seen by 3 or more cameras in {seen} of the {} frames \
             measured; at least 10 are needed (more --frames, or a recording where it moves)",
            args.observe.data.display(),
            frames.len()
        );
    }
    // The position prior: 1 % of the largest distance between two cameras (of 1 unit if they
    // all coincide).
    let span = centre_spread(&dataset.rig);
    let options = RefineOptions {
        position_prior: 0.01 * if span > 0.0 { span } else { 1.0 },
        rotation_prior_deg: 1.0,
        ..RefineOptions::default()
    };
    let limits = limits(args.min_offset);
    let before = check_rig(&sessions, &locate, limits);
    if before.off.is_empty() {
        print!(
            "{}",
            table(&args.observe.data, args.min_offset, &sessions, &before)
        );
        eprintln!(
            "no camera is off: nothing to refine, {} not written",
            args.out.display()
        );
        return Ok(());
    }
    if dataset.rig.len() - before.off.len() < 2 {
        bail!(
            "{}: {} of the {} cameras are off; at least two must agree to re-pose the others",
            args.observe.data.display(),
            before.off.len(),
            dataset.rig.len()
        );
    }
    let (refined, changes) = refine_poses(&dataset.rig, &frames, &before.off, &options);
    let after_sessions: Vec<Observations> = sessions
        .iter()
        .map(|s| Observations {
            cameras: refined.cameras().to_vec(),
            frames: s.frames.clone(),
        })
        .collect();
    let after = check_rig(&after_sessions, &locate, limits);
    geometry::calib::anipose::write(&refined, &args.out)?;
    println!("before:");
    print!(
        "{}",
        table(&args.observe.data, args.min_offset, &sessions, &before)
    );
    println!("after:");
    print!(
        "{}",
        table(&args.observe.data, args.min_offset, &after_sessions, &after)
    );
    println!("moved (only the cameras found off):");
    for (camera, change) in refined.cameras().iter().zip(&changes) {
        println!(
            "  {:<10} rotation {:.3} deg, position {:.2} units",
            camera.name, change.rotation_deg, change.position
        );
    }
    eprintln!(
        "wrote {}: the refined rig ({} frames with the subject seen by 3 or more cameras)",
        args.out.display(),
        seen
    );
    eprintln!(
        "note: the refined cameras agree with the others, but one subject centre per frame \
         does not pin a camera's true pose (on the synthetic benchmark a camera turned 1 \
         degree and moved 20 mm ended 3.4 degrees and 46 mm from its true pose): use the \
         refined rig where the cameras must agree, and recalibrate for a true pose"
    );
    Ok(())
}

/// Per measured frame of `session`, each view's subject centre where it is trusted (seen,
/// away from the image border).
fn correspondences(session: &Observations) -> Vec<FrameObservations> {
    session
        .frames
        .iter()
        .map(|views| views.iter().map(|d| trusted_centre(d.as_ref())).collect())
        .collect()
}
