//! One camera's recording as a single frame sequence: a video file, or chunk files played one
//! after the other (Rat7M's 3500-frame pieces). Frames are served from the shared cache, else
//! from a decoder kept open at the last position (so reading in order, or a little ahead,
//! never seeks), else from a fresh decoder seeking to the frame.

use crate::error::DataError;
use crate::video::cache::FrameCache;
use crate::video::decode::FrameReader;
use crate::video::probe::{probe, VideoInfo};
use image::RgbImage;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

/// Reading forward past at most this many frames is preferred to seeking.
const MAX_SKIP: usize = 48;

static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// The open decoder of a stream: the chunk it reads and the reader.
type Cursor = Option<(usize, FrameReader)>;

/// A camera's frames `0 .. frame_count()` over one or more files.
#[derive(Clone)]
pub struct VideoStream {
    id: u64,
    chunks: Vec<VideoInfo>,
    /// First frame of every chunk in the whole sequence.
    starts: Vec<usize>,
    frame_count: usize,
    cursor: Arc<Mutex<Cursor>>,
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
            return Err(DataError::Config(
                "a video stream needs at least one file".into(),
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
            cursor: Arc::new(Mutex::new(None)),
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
        let mut cursor = self.cursor.lock().unwrap_or_else(PoisonError::into_inner);
        let reusable = matches!(&*cursor, Some((c, reader))
            if *c == chunk && reader.size() == out_size
                && reader.next_index() <= local && local - reader.next_index() <= MAX_SKIP);
        if !reusable {
            *cursor = None;
            *cursor = Some((chunk, FrameReader::open(&self.chunks[chunk], local, size)?));
        }
        let result = read_until(cursor.as_mut().map(|(_, r)| r), local, &self.chunks[chunk]);
        if result.is_err() {
            *cursor = None;
        }
        let image = result?;
        cache.insert(key, image.clone());
        Ok(image)
    }
}

/// Reads `reader` up to and including frame `local`.
fn read_until(
    reader: Option<&mut FrameReader>,
    local: usize,
    chunk: &VideoInfo,
) -> Result<RgbImage, DataError> {
    let missing = || DataError::Video {
        path: chunk.path.clone(),
        message: format!("frame {local} could not be decoded"),
    };
    let reader = reader.ok_or_else(missing)?;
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
