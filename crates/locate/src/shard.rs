//! The localiser split over the tasks of a cluster array job (`locate --shard I/N`) and put
//! back together (`locate --merge`).
//!
//! The frames a session's track is measured on ([`crate::processed_frames`]) are cut into
//! chunks of at most [`CHUNK_FRAMES`] of them (or the number the first task records in the
//! shards folder's plan, beside the options every task must share), numbered session by
//! session; shard I of N takes the chunks whose number is I modulo N. A task estimates each
//! of its sessions' backgrounds from the same sampled frames an unsharded run samples (every
//! chunk repeats that work: `background_frames` frame sets, 32 by default, against 4,096
//! measured), measures its chunk's frames and writes their measurements (centre, confidence
//! and size of each frame, f64 in the shortest form that reads back exactly) and the views'
//! thresholds to a chunk file in `OUT.shards`, written atomically; a chunk already there is
//! skipped, so a stopped task is simply run again. The merge smooths, fills and sizes each
//! session's measurements into its track as [`crate::locate_session`] does, so the tracks
//! are byte-identical to an unsharded run's.

use crate::{
    frame_sets_read, measure_session, processed_frames, track_from_measurements, LocateOptions,
    Measurement, LOCATE,
};
use data::dataset::Dataset;
use data::track::SubjectTrack;
use data::DataError;
use run::shard::{
    chunks, missing_chunks, open_shards_folder, read_chunk_file, read_plan, shards_dir,
    write_chunk, Chunk, MissingChunks, ShardDone, ShardsFolderError,
};
use run::Shard;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Measured frames per chunk by default (a little over a minute of 60 fps video at frame
/// step 1).
pub const CHUNK_FRAMES: usize = 4096;

/// How the work of a sharded localisation is cut, and what it is cut from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Plan {
    chunk_frames: usize,
    sessions: Vec<String>,
    frame_counts: Vec<usize>,
    options: LocateOptions,
}

impl Plan {
    fn of(dataset: &Dataset, options: &LocateOptions, chunk_frames: usize) -> Plan {
        Plan {
            chunk_frames,
            sessions: dataset.sessions.iter().map(|s| s.name.clone()).collect(),
            frame_counts: dataset.sessions.iter().map(|s| s.frame_count).collect(),
            options: options.clone(),
        }
    }

    /// Every chunk of the work, in order.
    fn chunks(&self) -> Vec<Chunk> {
        let measured: Vec<usize> = self
            .frame_counts
            .iter()
            .map(|&count| processed_frames(count, self.options.frame_step).len())
            .collect();
        chunks(&measured, self.chunk_frames)
    }

    /// Why `self` (found in the folder) is not `wanted`'s plan.
    fn differs_from(&self, wanted: &Plan) -> String {
        let what = if self.chunk_frames != wanted.chunk_frames {
            format!(
                "cut the work into chunks of {} measured frames, not {}; use --chunk-frames {}",
                self.chunk_frames, wanted.chunk_frames, self.chunk_frames
            )
        } else if (&self.sessions, &self.frame_counts) != (&wanted.sessions, &wanted.frame_counts) {
            format!(
                "were located over sessions {} of {:?} frames, not {} of {:?}",
                self.sessions.join(", "),
                self.frame_counts,
                wanted.sessions.join(", "),
                wanted.frame_counts
            )
        } else {
            format!(
                "were located with other options ({:?}, not {:?}); give the same options",
                self.options, wanted.options
            )
        };
        format!("the shards so far {what}, or remove the folder")
    }
}

/// A sharded localisation that could not be done or merged.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// A session could not be read or located.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The shards folder could not be made, or its plan is not this task's.
    #[error(transparent)]
    Folder(#[from] ShardsFolderError),
    /// A chunk file could not be written.
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// A chunk file is unreadable or holds other frames than its name says.
    #[error("{}: {problem}", path.display())]
    ChunkFile {
        /// The chunk file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// The merge found chunks not located yet.
    #[error(transparent)]
    Missing(#[from] MissingChunks),
}

/// One chunk's file: its frames' measurements and the views' thresholds.
#[derive(Debug, Serialize, Deserialize)]
struct ChunkFile {
    session: String,
    start: usize,
    end: usize,
    thresholds: Vec<f64>,
    measurements: Vec<Measurement>,
}

/// The file of chunk number `number` of `chunk` in `dir`.
fn chunk_path(dir: &Path, number: usize, chunk: &Chunk) -> PathBuf {
    dir.join(format!(
        "chunk-{number:06}-session-{:04}-measured-{}-{}.json",
        chunk.session, chunk.frames.start, chunk.frames.end
    ))
}

/// Reads a chunk file and checks it holds `chunk` of `plan` (`None` when there is none).
fn read_chunk(path: &Path, chunk: &Chunk, plan: &Plan) -> Result<Option<ChunkFile>, ShardError> {
    let problem = |problem: String| ShardError::ChunkFile {
        path: path.to_path_buf(),
        problem,
    };
    let Some(file) = read_chunk_file::<ChunkFile>(path, "subject measurements")? else {
        return Ok(None);
    };
    if file.session != plan.sessions[chunk.session]
        || (file.start, file.end) != (chunk.frames.start, chunk.frames.end)
        || file.measurements.len() != chunk.frames.len()
    {
        return Err(problem(format!(
            "holds {} measurements of session {} from {} to {}, not the chunk its name says; \
             remove the shards folder and locate the shards again",
            file.measurements.len(),
            file.session,
            file.start,
            file.end
        )));
    }
    Ok(Some(file))
}

/// Measures shard `shard`'s chunks of at most `chunk_frames` (> 0) measured frames of
/// `dataset` into the shards folder of the tracks folder `out`, skipping chunks already
/// there (refused when an earlier shard cut the work otherwise or used other options);
/// `progress(done, total)` counts this shard's frame sets, background samples included. A
/// set `stop` ends it between batches of frames (an I/O error of kind `Interrupted`), the
/// chunks written so far kept.
pub fn locate_shard(
    dataset: &Dataset,
    options: &LocateOptions,
    out: &Path,
    shard: Shard,
    chunk_frames: usize,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ShardDone, ShardError> {
    options.validate()?;
    if chunk_frames == 0 {
        return Err(
            DataError::setting("chunk_frames", "a chunk needs at least 1 measured frame").into(),
        );
    }
    let plan = Plan::of(dataset, options, chunk_frames);
    let dir = shards_dir(out);
    open_shards_folder(&dir, LOCATE, &plan, |found| found.differs_from(&plan))?;
    let all = plan.chunks();
    let mine = shard.mine(&all);
    let frames_of = |chunk: &Chunk| {
        let session = &dataset.sessions[chunk.session];
        processed_frames(session.frame_count, options.frame_step)[chunk.frames.clone()].to_vec()
    };
    let read = |chunk: &Chunk| {
        frame_sets_read(&dataset.sessions[chunk.session], options, &frames_of(chunk))
    };
    let total: usize = mine.iter().map(|(_, c)| read(c)).sum();
    let (mut done, mut located, mut skipped) = (0, 0, 0);
    for (number, chunk) in &mine {
        let session = &dataset.sessions[chunk.session];
        let path = chunk_path(&dir, *number, chunk);
        if read_chunk(&path, chunk, &plan)?.is_some() {
            skipped += 1;
            done += read(chunk);
            progress(done, total);
            continue;
        }
        let (measurements, thresholds) =
            measure_session(session, options, &frames_of(chunk), stop, &mut |n| {
                progress(done + n, total)
            })?;
        let file = ChunkFile {
            session: session.name.clone(),
            start: chunk.frames.start,
            end: chunk.frames.end,
            thresholds,
            measurements,
        };
        write_chunk(&path, &file)?;
        located += 1;
        done += read(chunk);
    }
    Ok(ShardDone {
        dir,
        done: located,
        skipped,
        mine: mine.len(),
        total: all.len(),
    })
}

/// The tracks of every session of `dataset`, from the chunks its shards measured into the
/// shards folder of the tracks folder `out`, as [`crate::locate_session`] would have made
/// them with `options`; refused, naming the first, while any chunk is missing, and when the
/// shards were located with other options or over other sessions.
pub fn merge_shards(
    dataset: &Dataset,
    options: &LocateOptions,
    out: &Path,
) -> Result<Vec<SubjectTrack>, ShardError> {
    let dir = shards_dir(out);
    let Some(plan) = read_plan::<Plan>(&dir)? else {
        return Err(ShardError::ChunkFile {
            path: dir,
            problem: "no shard has run (`locate --shard I/N` writes this folder)".into(),
        });
    };
    let wanted = Plan::of(dataset, options, plan.chunk_frames);
    if plan != wanted {
        return Err(ShardsFolderError::File {
            path: dir.join(run::shard::PLAN),
            problem: plan.differs_from(&wanted),
        }
        .into());
    }
    let all = plan.chunks();
    let path = |number, chunk: &Chunk| chunk_path(&dir, number, chunk);
    let words = ("located", "measured frames");
    if let Some(missing) = missing_chunks(&dir, &all, &plan.sessions, path, words) {
        return Err(missing.into());
    }
    let mut tracks = Vec::with_capacity(dataset.sessions.len());
    for (index, session) in dataset.sessions.iter().enumerate() {
        let frames = processed_frames(session.frame_count, options.frame_step);
        let mut measurements = Vec::with_capacity(frames.len());
        let mut thresholds = Vec::new();
        for (number, chunk) in all.iter().enumerate().filter(|(_, c)| c.session == index) {
            let path = chunk_path(&dir, number, chunk);
            let file = read_chunk(&path, chunk, &plan)?.ok_or_else(|| ShardError::ChunkFile {
                path: path.clone(),
                problem: "removed while merging".into(),
            })?;
            thresholds = file.thresholds;
            measurements.extend(file.measurements);
        }
        tracks.push(track_from_measurements(
            session,
            &frames,
            &measurements,
            &thresholds,
            options,
        )?);
    }
    Ok(tracks)
}
