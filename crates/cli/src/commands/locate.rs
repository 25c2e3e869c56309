//! `bkind3d locate --data DIR`: the label-free subject localiser (the `locate` crate) on every
//! session: the subject's 3D centre per frame from where the images move, triangulated across
//! the views, with its confidence, written as `DIR/bkind3d-locate/<session>.csv` (or `--out`),
//! and a picture of each track over the views. Datasets then place their reconstruction cube
//! on the subject's motion. The tracks folder is written whole or not at all (staged, locked,
//! marked as `locate`'s), and Ctrl-C or SIGTERM stops with status 130 leaving it as it was.
//! With `--shard I/N` (or in a Slurm array job) it measures one shard's chunks of frames into
//! `OUT.shards`, and `--merge` then writes the tracks from them.

use crate::args::DataArgs;
use crate::interrupt::{self, Interrupted};
use crate::progress;
use anyhow::{Context, Result};
use data::track::track_path;
use data::track::SubjectTrack;
use data::{Dataset, OpenOptions};
use locate::shard::{locate_shard, merge_shards, CHUNK_FRAMES};
use locate::{draw_track, locate_session_until, LocateOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// Arguments of `bkind3d locate`.
#[derive(clap::Args)]
pub struct Args {
    /// The dataset folder.
    #[arg(long)]
    data: PathBuf,
    /// Folder for the tracks (default: DATA/bkind3d-locate, where datasets look for them).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Measure every n-th frame and interpolate the rest (long recordings; 1 to 10000).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    frame_step: u64,
    /// Also draw each track over its views into `<out>/<session>.png`.
    #[arg(long)]
    pictures: bool,
    /// Compare each frame with the background as it is, without first matching its
    /// brightness to the background's (for cameras with fixed exposure under steady light).
    #[arg(long)]
    no_light_correction: bool,
    /// Keep each view's plain per-pixel median as its background even when no view finds the
    /// subject in a quarter or more of the sampled frames (by default the subject is then
    /// taken to rest inside it, and left out of the background's median).
    #[arg(long)]
    plain_background: bool,
    /// Locate only shard I of N (0 <= I < N) of the work, chunks of at most --chunk-frames
    /// measured frames of a session, into OUT.shards, skipping chunks already there;
    /// `--merge` with the same options then writes the tracks. Default in a Slurm array job:
    /// the task's SLURM_ARRAY_TASK_ID (from SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT.
    #[arg(long, conflicts_with = "merge")]
    shard: Option<run::Shard>,
    /// Measured frames per chunk of a sharded localisation (at least 1); every shard of one
    /// localisation uses the first shard's.
    #[arg(long, default_value_t = CHUNK_FRAMES as u64, value_parser = clap::value_parser!(u64).range(1..))]
    chunk_frames: u64,
    /// Write the tracks (and pictures) from the chunks that `--shard` runs with the same
    /// options measured, as one `locate` would have written them.
    #[arg(long)]
    merge: bool,
    #[command(flatten)]
    data_args: DataArgs,
}

/// Runs `bkind3d locate`. Every session is located into a staged copy of the tracks folder,
/// swapped in only when all are done: a failure or a signal leaves the old tracks whole.
pub fn run(args: Args) -> Result<()> {
    let options = args.data_args.apply(&OpenOptions::default());
    let dataset = Dataset::open_with(&args.data, &options)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.data.join(data::project::TRACKS));
    let locate = LocateOptions {
        frame_step: args.frame_step as usize,
        correct_light: !args.no_light_correction,
        subject_free_background: !args.plain_background,
        ..LocateOptions::default()
    };
    locate.validate()?;
    let stop = interrupt::stop_flag();
    if args.merge {
        let tracks = merge_shards(&dataset, &locate, &out)?;
        let mut merged = tracks.into_iter();
        write_tracks(&dataset, &out, args.pictures, &|| false, &mut |_| {
            Ok(merged.next().expect("a track per session"))
        })?;
        eprintln!(
            "merged the shards' measurements of {} session(s) into {}",
            dataset.sessions.len(),
            out.display()
        );
        return Ok(());
    }
    if let Some(shard) = crate::args::shard_or_slurm(args.shard, "locate")? {
        let done = locate_shard(
            &dataset,
            &locate,
            &out,
            shard,
            args.chunk_frames as usize,
            stop,
            &mut progress::callback("locating", "frame sets"),
        );
        let done = match done {
            Err(_) if stop.load(Ordering::SeqCst) => {
                eprintln!("interrupted: the chunks written so far are kept");
                return Err(Interrupted.into());
            }
            done => done?,
        };
        let merge = "`bkind3d locate --merge` with the same options writes the tracks";
        eprintln!("{}", done.summary(shard, "located", merge));
        return Ok(());
    }
    let interrupted = || stop.load(Ordering::SeqCst);
    write_tracks(
        &dataset,
        &out,
        args.pictures,
        &interrupted,
        &mut |session| {
            let mut bar = progress::callback("locating", "frames");
            match locate_session_until(session, &locate, stop, &mut bar) {
                Err(_) if interrupted() => Err(Interrupted.into()),
                located => located.with_context(|| {
                    format!(
                        "locating session {} of {} (no track was written)",
                        session.name,
                        args.data.display()
                    )
                }),
            }
        },
    )
}

/// Writes the track `track_of` gives for each session of `dataset` (and, with `pictures`,
/// its picture) into a staged copy of the tracks folder `out`, swapped in once all are
/// written, then says what was found in each; when `interrupted` says so, before a track
/// or before the swap, stops with [`Interrupted`] and leaves `out` as it was.
fn write_tracks(
    dataset: &Dataset,
    out: &Path,
    pictures: bool,
    interrupted: &dyn Fn() -> bool,
    track_of: &mut dyn FnMut(&data::Session) -> Result<SubjectTrack>,
) -> Result<()> {
    let stopped = || -> Result<()> {
        eprintln!(
            "interrupted: no tracks written ({} is as it was)",
            out.display()
        );
        Err(Interrupted.into())
    };
    locate::adopt_unmarked(out)?;
    let staged = files::StagedDir::new(out, locate::LOCATE)?;
    let mut notes = Vec::new();
    for session in &dataset.sessions {
        let track = match track_of(session) {
            Err(_) if interrupted() => return stopped(),
            track => track?,
        };
        notes.push(write_track(session, &track, staged.path(), out, pictures)?);
    }
    if interrupted() {
        return stopped();
    }
    staged.commit()?;
    for note in notes {
        eprintln!("{note}");
    }
    Ok(())
}

/// Writes `session`'s track (and its picture) into the staged tracks folder `staged` of
/// `out`; returns the line that says what was found.
fn write_track(
    session: &data::Session,
    track: &SubjectTrack,
    staged: &Path,
    out: &Path,
    picture: bool,
) -> Result<String> {
    let path = track_path(staged, &session.name);
    track.write_csv(&path)?;
    if picture {
        draw_track(session, track, &path.with_extension("png"))?;
    }
    Ok(format!(
        "{}: {} of {} frames measured, subject about {:.0} units, suggested cube side {:.0}; {}",
        session.name,
        track.measured,
        track.len(),
        track.size,
        track.suggested_side,
        track_path(out, &session.name).display()
    ))
}
