//! Prediction split over the tasks of a cluster array job (`predict --shard I/N`) and put
//! back together (`merge`).
//!
//! The work is cut into chunks of at most [`CHUNK_FRAMES`] frames (or another multiple of the
//! batch size, which the first shard records in the folder's `plan.json` and the others and
//! the merge follow) of one session, numbered session by session; shard I of N takes the
//! chunks whose number is I modulo N. Each chunk's
//! keypoints go to their own file in the shards folder (`OUT.shards`, beside the predictions
//! folder OUT), written atomically, and a chunk whose file is already there is skipped, so a
//! shard that was stopped or failed is simply run again. The merge reads every chunk and
//! writes the predictions folder as one `predict` would. Chunks start at multiples of the
//! batch size, so every batch through the network is the one an unsharded run sees, and the
//! merged folder is byte-identical to it (at the same thread count). The chunk files are
//! JSON: the keypoints' f64 values are written in their shortest form that reads back
//! exactly.

use super::dataset::{
    open_request, write_folder, Announce, Folder, Outputs, PredictRun, Predicted, BATCH,
};
use super::{PredictError, Predictor, SessionKeypoints};
pub use run::shard::{chunks, shards_dir, Chunk};
use run::shard::{
    missing_chunks, open_shards_folder, read_chunk_file, read_plan, write_chunk, ShardDone,
    ShardsFolderError,
};
use run::Shard;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Frames per chunk by default: a multiple of the batch size (about a minute of 60 fps
/// video).
pub const CHUNK_FRAMES: usize = 256 * BATCH;

/// How the work of a sharded prediction is cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
struct Plan {
    chunk_frames: usize,
}

/// The command whose marker the shards folder carries.
const COMMAND: &str = "predict";

/// Checks `chunk_frames` is a positive multiple of the batch size.
pub fn check_chunk_frames(chunk_frames: usize) -> Result<(), String> {
    if chunk_frames == 0 || !chunk_frames.is_multiple_of(BATCH) {
        return Err(format!(
            "chunks of {chunk_frames} frames: a chunk must be a positive multiple of the batch \
             size, {BATCH} frames, so that every batch is the one an unsharded run sees"
        ));
    }
    Ok(())
}

impl From<ShardsFolderError> for PredictError {
    fn from(error: ShardsFolderError) -> PredictError {
        match error {
            ShardsFolderError::Output(e) => PredictError::ShardOutput(e),
            ShardsFolderError::File { path, problem } => PredictError::ShardFile { path, problem },
        }
    }
}

/// One chunk's file: what it was predicted with, and its keypoints.
#[derive(Debug, Serialize, Deserialize)]
struct ChunkFile {
    session: String,
    start: usize,
    end: usize,
    weights: PathBuf,
    step: u64,
    cameras: Vec<String>,
    keypoints: usize,
    positions: Vec<[f64; 3]>,
    confidence: Vec<f64>,
}

/// The file of chunk number `number` of `chunk` in `dir`.
fn chunk_path(dir: &Path, number: usize, chunk: &Chunk) -> PathBuf {
    dir.join(format!(
        "chunk-{number:06}-session-{:04}-frames-{}-{}.json",
        chunk.session, chunk.frames.start, chunk.frames.end
    ))
}

/// Reads a chunk file and checks it holds `chunk` predicted as `expected` says (`None` when
/// there is no file).
fn read_chunk(
    path: &Path,
    chunk: &Chunk,
    expected: &Expected,
) -> Result<Option<SessionKeypoints>, PredictError> {
    let problem = |problem: String| PredictError::ShardFile {
        path: path.to_path_buf(),
        problem,
    };
    let Some(file) = read_chunk_file::<ChunkFile>(path, "predicted keypoints")? else {
        return Ok(None);
    };
    let frames = chunk.frames.len();
    let mismatch = if file.session != expected.sessions[chunk.session] {
        Some(format!("session '{}'", file.session))
    } else if (file.start, file.end) != (chunk.frames.start, chunk.frames.end) {
        Some(format!("frames {}-{}", file.start, file.end))
    } else if (&file.weights, file.step) != (&expected.weights, expected.step) {
        Some(format!(
            "the weights {} at step {}",
            file.weights.display(),
            file.step
        ))
    } else if file.cameras != expected.cameras {
        Some(format!("cameras {}", file.cameras.join(", ")))
    } else if file.keypoints != expected.keypoints
        || file.positions.len() != frames * file.keypoints
        || file.confidence.len() != file.positions.len()
    {
        Some(format!("{} keypoints", file.keypoints))
    } else {
        None
    };
    if let Some(found) = mismatch {
        return Err(problem(format!(
            "predicted with {found}, not as this prediction asks; remove the shards folder and \
             predict the shards again"
        )));
    }
    Ok(Some(SessionKeypoints {
        positions: file.positions,
        confidence: file.confidence,
    }))
}

/// What every chunk file of a prediction must say.
struct Expected {
    sessions: Vec<String>,
    weights: PathBuf,
    step: u64,
    cameras: Vec<String>,
    keypoints: usize,
}

impl Expected {
    fn of(predictor: &Predictor, dataset: &data::Dataset, cameras: &[String]) -> Expected {
        Expected {
            sessions: dataset.sessions.iter().map(|s| s.name.clone()).collect(),
            weights: predictor.weights.clone(),
            step: predictor.step,
            cameras: cameras.to_vec(),
            keypoints: predictor.keypoint_count(),
        }
    }
}

/// Predicts shard `shard`'s chunks of `chunk_frames` frames of `request` into the shards
/// folder beside its predictions folder, skipping chunks already there (refused when an
/// earlier shard cut the work into chunks of another size); `progress(done, total)` counts this
/// shard's frame sets. A set stop flag ends it before the next batch with
/// [`PredictError::Interrupted`], the chunks written so far kept.
pub fn predict_shard(
    request: &PredictRun,
    shard: Shard,
    chunk_frames: usize,
    device: tch::Device,
    announce: &mut Announce<'_>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ShardDone, PredictError> {
    check_chunk_frames(chunk_frames).map_err(|problem| PredictError::ShardFile {
        path: PathBuf::from("--chunk-frames"),
        problem,
    })?;
    let opened = open_request(request, device, announce)?;
    let (predictor, dataset) = (&opened.predictor, &opened.dataset);
    crate::network::memory::check_fits(
        &predictor.preset.model,
        request.batch_size,
        opened.views.len(),
    )?;
    let dir = shards_dir(&opened.out);
    open_shards_folder(&dir, COMMAND, &Plan { chunk_frames }, |found| {
        format!(
            "the shards so far cut the work into chunks of {} frames, not {}; predict with \
             --chunk-frames {} or remove the folder",
            found.chunk_frames, chunk_frames, found.chunk_frames
        )
    })?;
    let expected = Expected::of(predictor, dataset, &opened.cameras);
    let counts: Vec<usize> = dataset.sessions.iter().map(|s| s.frame_count).collect();
    let all = chunks(&counts, chunk_frames);
    let mine = shard.mine(&all);
    let total: usize = mine.iter().map(|(_, c)| c.frames.len()).sum();
    let (mut done, mut predicted, mut skipped) = (0, 0, 0);
    for (number, chunk) in &mine {
        let path = chunk_path(&dir, *number, chunk);
        if read_chunk(&path, chunk, &expected)?.is_some() {
            skipped += 1;
            done += chunk.frames.len();
            progress(done, total);
            continue;
        }
        let keypoints = predictor.predict_frames(
            dataset,
            chunk.session,
            chunk.frames.clone(),
            &opened.views,
            request.batch_size,
            request.stop,
            &mut |n| progress(done + n, total),
        )?;
        let file = ChunkFile {
            session: expected.sessions[chunk.session].clone(),
            start: chunk.frames.start,
            end: chunk.frames.end,
            weights: expected.weights.clone(),
            step: expected.step,
            cameras: expected.cameras.clone(),
            keypoints: expected.keypoints,
            positions: keypoints.positions,
            confidence: keypoints.confidence,
        };
        write_chunk(&path, &file)?;
        predicted += 1;
        done += chunk.frames.len();
    }
    Ok(ShardDone {
        dir,
        done: predicted,
        skipped,
        mine: mine.len(),
        total: all.len(),
    })
}

/// Writes `request`'s predictions folder from the chunks its shards predicted, as one
/// `predict` run would have written it (the network is loaded for its skeleton, not run);
/// refused, naming the first, while any chunk is missing.
pub fn merge_shards(
    request: &PredictRun,
    outputs: &Outputs,
    device: tch::Device,
    announce: &mut Announce<'_>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Predicted, PredictError> {
    let opened = open_request(request, device, announce)?;
    let dir = shards_dir(&opened.out);
    let expected = Expected::of(&opened.predictor, &opened.dataset, &opened.cameras);
    let counts: Vec<usize> = opened
        .dataset
        .sessions
        .iter()
        .map(|s| s.frame_count)
        .collect();
    let Some(plan) = read_plan::<Plan>(&dir)? else {
        return Err(PredictError::ShardFile {
            path: dir,
            problem: "no shard has run (`predict --shard I/N` writes this folder)".into(),
        });
    };
    let all = chunks(&counts, plan.chunk_frames);
    let path = |number, chunk: &Chunk| chunk_path(&dir, number, chunk);
    let words = ("predicted", "frames");
    if let Some(missing) = missing_chunks(&dir, &all, &expected.sessions, path, words) {
        return Err(PredictError::ShardsMissing(missing));
    }
    let mut from_chunks = |session: usize, progress: &mut dyn FnMut(usize)| {
        let mut keypoints = SessionKeypoints {
            positions: Vec::new(),
            confidence: Vec::new(),
        };
        for (number, chunk) in all.iter().enumerate().filter(|(_, c)| c.session == session) {
            let path = chunk_path(&dir, number, chunk);
            let read =
                read_chunk(&path, chunk, &expected)?.ok_or_else(|| PredictError::ShardFile {
                    path: path.clone(),
                    problem: "removed while merging".into(),
                })?;
            keypoints.positions.extend(read.positions);
            keypoints.confidence.extend(read.confidence);
            progress(chunk.frames.end);
        }
        Ok(keypoints)
    };
    let folder = Folder {
        predictor: &opened.predictor,
        run: &request.run,
        dataset: &opened.dataset,
        views: &opened.views,
        out: &opened.out,
    };
    let sessions = write_folder(&folder, outputs, &mut from_chunks, progress)?;
    Ok(opened.predicted(sessions))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_chunks_start_at_batch_multiples() {
        let all = chunks(&[CHUNK_FRAMES * 2 + 5, 3], CHUNK_FRAMES);
        assert!(all.iter().all(|c| c.frames.start % BATCH == 0));
        assert_eq!(chunks(&[40], 16).len(), 3);
        assert!(check_chunk_frames(16).is_ok());
        assert!(check_chunk_frames(0).is_err() && check_chunk_frames(24).is_err());
    }
}
