//! One camera's recording as a single frame sequence: a video file, or chunk files played one
//! after the other (Rat7M's 3500-frame pieces). Frames are served from the shared cache, else
//! from one of a few decoders kept open where their last reads left them (so reading in
//! order, or a little ahead, never seeks, even when two positions are read in turn, as a
//! training pair's frames t and t + k are, or by two threads), else from a fresh decoder
//! seeking to the frame.

use crate::error::DataError;
use crate::video::cache::FrameCache;
use crate::video::decode::FrameReader;
use crate::video::probe::{probe, VideoInfo};
use image::RgbImage;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

/// Reading forward past at most this many frames is preferred to seeking.
const MAX_SKIP: usize = 48;

/// Decoders a stream keeps open: two interleaved positions (a pair's frames t and t + k)
/// read by two threads. Each is an ffmpeg process holding a few frames (about 100 MB at
/// 1080p).
const OPEN_DECODERS: usize = 4;

static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// An open decoder of a stream: the chunk it reads and the reader.
type Cursor = (usize, FrameReader);

/// A camera's frames `0 .. frame_count()` over one or more files.
#[derive(Clone)]
pub struct VideoStream {
    id: u64,
    chunks: Vec<VideoInfo>,
    /// First frame of every chunk in the whole sequence.
    starts: Vec<usize>,
    frame_count: usize,
    /// The decoders not in use, least recently used first.
    cursors: Arc<Mutex<Vec<Cursor>>>,
    /// Decoders opened so far (each one a seek or a start).
    opened: Arc<AtomicUsize>,
}

impl VideoStream {
    /// Probes `files` (in parallel; played in the given order); they must share size and
    /// frame rate.
    pub fn open(files: &[PathBuf]) -> Result<VideoStream, DataError> {
        let chunks = files
            .par_iter()
            .map(|f| probe(f))
            .collect::<Result<Vec<_>, _>>()?;
        VideoStream::from_chunks(chunks)
    }

    /// A stream of already probed chunks, checked for a common size and frame rate.
    pub fn from_chunks(chunks: Vec<VideoInfo>) -> Result<VideoStream, DataError> {
        let Some(first) = chunks.first() else {
            return Err(DataError::setting(
                "videos",
                "a video stream needs at least one file",
            ));
        };
        for chunk in &chunks[1..] {
            if chunk.size != first.size || (chunk.fps - first.fps).abs() > 1e-6 * first.fps {
                return Err(DataError::Video {
                    path: chunk.path.clone(),
                    message: format!(
                        "is {}x{} at {} fps, but {} (the same camera) is {}x{} at {} fps",
                        chunk.size[0],
                        chunk.size[1],
                        chunk.fps,
                        first.path.display(),
                        first.size[0],
                        first.size[1],
                        first.fps
                    ),
                });
            }
        }
        let mut starts = Vec::with_capacity(chunks.len());
        let mut frame_count = 0;
        for chunk in &chunks {
            starts.push(frame_count);
            frame_count += chunk.frame_count();
        }
        Ok(VideoStream {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            chunks,
            starts,
            frame_count,
            cursors: Arc::new(Mutex::new(Vec::new())),
            opened: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// Frames in all chunks together.
    pub fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// Decoded frame size `[width, height]`.
    pub fn size(&self) -> [u32; 2] {
        self.chunks[0].size
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.chunks[0].fps
    }

    /// The probed files, in play order.
    pub fn chunks(&self) -> &[VideoInfo] {
        &self.chunks
    }

    /// Frame `n` of the whole sequence, decoded to `size` (`None`: the video's size).
    pub fn frame(
        &self,
        n: usize,
        size: Option<[u32; 2]>,
        cache: &FrameCache,
    ) -> Result<RgbImage, DataError> {
        let out_size = size.unwrap_or(self.size());
        let key = (self.id, n, out_size);
        if let Some(image) = cache.get(&key) {
            return Ok(image);
        }
        if n >= self.frame_count {
            return Err(DataError::Video {
                path: self.chunks[self.chunks.len() - 1].path.clone(),
                message: format!(
                    "no frame {n}: the camera's videos hold {} frames",
                    self.frame_count
                ),
            });
        }
        let chunk = self.starts.partition_point(|&s| s <= n) - 1;
        let local = n - self.starts[chunk];
        let mut reader = match self.take_cursor(chunk, local, out_size) {
            Some(reader) => reader,
            None => {
                self.opened.fetch_add(1, Ordering::Relaxed);
                FrameReader::open(&self.chunks[chunk], local, size)?
            }
        };
        let image = read_until(&mut reader, local, &self.chunks[chunk])?;
        self.put_back((chunk, reader));
        cache.insert(key, image.clone());
        Ok(image)
    }

    /// Decoders this stream (and its clones) opened so far: one per seek.
    pub fn decoders_opened(&self) -> usize {
        self.opened.load(Ordering::Relaxed)
    }

    /// The open decoder of `chunk` at `out_size` that reaches frame `local` with the fewest
    /// frames skipped (at most [`MAX_SKIP`]), taken out of the pool.
    fn take_cursor(&self, chunk: usize, local: usize, out_size: [u32; 2]) -> Option<FrameReader> {
        let mut cursors = self.lock_cursors();
        let best = cursors
            .iter()
            .enumerate()
            .filter(|(_, (c, reader))| {
                *c == chunk
                    && reader.size() == out_size
                    && reader.next_index() <= local
                    && local - reader.next_index() <= MAX_SKIP
            })
            .min_by_key(|(_, (_, reader))| local - reader.next_index())
            .map(|(i, _)| i)?;
        Some(cursors.remove(best).1)
    }

    /// Returns a decoder to the pool, closing the least recently used one beyond
    /// [`OPEN_DECODERS`].
    fn put_back(&self, cursor: Cursor) {
        let mut cursors = self.lock_cursors();
        cursors.push(cursor);
        if cursors.len() > OPEN_DECODERS {
            cursors.remove(0);
        }
    }

    fn lock_cursors(&self) -> std::sync::MutexGuard<'_, Vec<Cursor>> {
        self.cursors.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Reads `reader` up to and including frame `local`.
fn read_until(
    reader: &mut FrameReader,
    local: usize,
    chunk: &VideoInfo,
) -> Result<RgbImage, DataError> {
    let missing = || DataError::Video {
        path: chunk.path.clone(),
        message: format!("frame {local} could not be decoded"),
    };
    loop {
        let index = reader.next_index();
        let frame = reader.read_next()?.ok_or_else(missing)?;
        if index == local {
            return Ok(frame);
        }
    }
}

impl PartialEq for VideoStream {
    /// Streams are equal when they play the same probed files (decoder state is ignored).
    fn eq(&self, other: &Self) -> bool {
        self.chunks == other.chunks
    }
}

impl std::fmt::Debug for VideoStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoStream")
            .field(
                "files",
                &self.chunks.iter().map(|c| &c.path).collect::<Vec<_>>(),
            )
            .field("frame_count", &self.frame_count)
            .finish()
    }
}
