//! `bkind3d locate --data DIR`: the label-free subject localiser (the `locate` crate) on every
//! session: the subject's 3D centre per frame from where the images move, triangulated across
//! the views, with its confidence, written as `DIR/bkind3d-locate/<session>.csv` (or `--out`),
//! and a picture of each track over the views. Datasets then place their reconstruction cube
//! on the subject's motion.

use crate::args::DataArgs;
use crate::progress;
use anyhow::{Context, Result};
use data::track::track_path;
use data::{Dataset, OpenOptions};
use locate::{draw_track, locate_session, LocateOptions};
use std::path::PathBuf;

/// Arguments of `bkind3d locate`.
#[derive(clap::Args)]
pub struct Args {
    /// The dataset folder.
    #[arg(long)]
    data: PathBuf,
    /// Folder for the tracks (default: DATA/bkind3d-locate, where datasets look for them).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Measure every n-th frame and interpolate the rest (long recordings).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    frame_step: u64,
    /// Also draw each track over its views into `<out>/<session>.png`.
    #[arg(long)]
    pictures: bool,
    /// Compare each frame with the background as it is, without first matching its
    /// brightness to the background's (for cameras with fixed exposure under steady light).
    #[arg(long)]
    no_light_correction: bool,
    #[command(flatten)]
    data_args: DataArgs,
}

/// Runs `bkind3d locate`.
pub fn run(args: Args) -> Result<()> {
    let options = args.data_args.apply(&OpenOptions::default());
    let dataset = Dataset::open_with(&args.data, &options)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.data.join(data::project::TRACKS));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let locate = LocateOptions {
        frame_step: args.frame_step as usize,
        correct_light: !args.no_light_correction,
        ..LocateOptions::default()
    };
    for session in &dataset.sessions {
        let mut bar = progress::callback("locating", "frames");
        let track = locate_session(session, &locate, &mut bar)?;
        let path = track_path(&out, &session.name);
        track.write_csv(&path)?;
        eprintln!(
            "{}: {} of {} frames measured, subject about {:.0} units, suggested cube side {:.0}; {}",
            session.name,
            track.measured,
            track.len(),
            track.size,
            track.suggested_side,
            path.display()
        );
        if args.pictures {
            let picture = path.with_extension("png");
            draw_track(session, &track, &picture)?;
        }
    }
    Ok(())
}
