//! The training frames on disk: every frame set a run needs, decoded and resized once per
//! (dataset, input size, view set) into one file of raw `u8` pixels, and read back by
//! position for each batch. Training memory does not grow with the recording's length (the
//! file is read with positioned reads, so the pages stay in the kernel's page cache, not in
//! the process), and a second run on the same data skips the decoding.
//!
//! The file: a magic line, the length of a JSON header, the header (format, input size,
//! views, the fingerprint of the sources, and the frames of every session), zero padding to a
//! 4 KiB boundary, then one `[V, 3, S, S]` block per frame set in header order. A file whose
//! header does not parse, whose length disagrees with its header, whose fingerprint differs
//! (a source file changed size or time) or that lacks a requested frame is rebuilt, never
//! trusted; a build goes to a temporary file renamed into place when complete.

use super::BatchError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use tch::{Device, Kind, Tensor};

/// First bytes of a cache file.
const MAGIC: &[u8; 14] = b"BKIND3DFRAMES\n";
/// Version of the layout; files of another version are rebuilt.
const FORMAT: u32 = 1;
/// The body starts at a multiple of this.
const ALIGN: u64 = 4096;
/// Frame sets decoded in parallel at a time while building.
const BUILD_CHUNK: usize = 64;

/// A stored frame set: session frame `t` and the clock frames `offset` after it (0: frame `t`
/// itself; a pair's second frame: its gap).
pub type FrameKey = (usize, usize);

/// The frames of one session a run needs (any order, duplicates allowed).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameRequest {
    /// Session name.
    pub session: String,
    /// The frame sets.
    pub frames: Vec<FrameKey>,
}

/// Which cache file, and what its content must match.
#[derive(Clone, Debug)]
pub struct StoreSpec {
    /// The folder of cache files.
    pub dir: PathBuf,
    /// What identifies the file (dataset, input size, views): hashed into its name.
    pub identity: String,
    /// What identifies the content (the source files with their sizes and times, the resize
    /// rule): a mismatch rebuilds the file.
    pub fingerprint: String,
    /// Views per frame set V.
    pub views: usize,
    /// Side S of the square frames.
    pub size: u32,
}

/// Why a cache file was (re)built, or that it was reused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StoreStatus {
    /// The file was there, complete and current.
    Reused,
    /// The file was written; why.
    Built(String),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Header {
    format: u32,
    size: u32,
    views: usize,
    fingerprint: String,
    /// Per session, its frame sets in file order (sorted, unique).
    sessions: Vec<FrameRequest>,
}

/// An open cache file.
#[derive(Debug)]
pub struct FrameStore {
    file: File,
    path: PathBuf,
    body_offset: u64,
    set_bytes: usize,
    views: usize,
    size: u32,
    /// Row of each session's first frame, and its sorted frames.
    sessions: Vec<(String, usize, Vec<FrameKey>)>,
}

impl FrameStore {
    /// Opens the file of `spec` when it holds every requested frame set and is current, else
    /// builds it, decoding each frame set with `load(request index, key)` (`[V, 3, S, S]`
    /// u8); `progress(done, total)` follows the build.
    pub fn open_or_build(
        spec: &StoreSpec,
        requests: &[FrameRequest],
        load: &(dyn Fn(usize, FrameKey) -> Result<Tensor, BatchError> + Sync),
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(FrameStore, StoreStatus), BatchError> {
        let path = spec
            .dir
            .join(format!("{}.frames", short_hash(&spec.identity)));
        let wanted = normalized(requests);
        let reason = match FrameStore::open(&path, spec) {
            Ok(cache) if cache.holds(&wanted) => return Ok((cache, StoreStatus::Reused)),
            Ok(_) => "it lacks frames this run needs".to_string(),
            Err(problem) => problem,
        };
        std::fs::create_dir_all(&spec.dir).map_err(|source| BatchError::CacheIo {
            path: spec.dir.clone(),
            source,
        })?;
        files::remove_stale(&spec.dir)?;
        build(&path, spec, &wanted, load, progress)?;
        let cache = FrameStore::open(&path, spec).map_err(|problem| BatchError::Cache {
            path: path.clone(),
            problem: format!("just written, yet {problem}"),
        })?;
        Ok((cache, StoreStatus::Built(reason)))
    }

    /// Opens `path` if it is a complete, current cache of `spec`; else says why not.
    fn open(path: &Path, spec: &StoreSpec) -> Result<FrameStore, String> {
        let mut file = File::open(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => "none held these frames yet".to_string(),
            _ => format!("it cannot be opened ({e})"),
        })?;
        let mut magic = [0u8; MAGIC.len()];
        let mut length = [0u8; 8];
        file.read_exact(&mut magic)
            .and_then(|()| file.read_exact(&mut length))
            .map_err(|_| "it is truncated (no header)".to_string())?;
        if &magic != MAGIC {
            return Err("it is not a bkind3d frame cache".into());
        }
        let length = u64::from_le_bytes(length);
        let on_disk = file.metadata().map_err(|e| e.to_string())?.len();
        if length > on_disk {
            return Err("it is truncated (header)".into());
        }
        let mut text = vec![0u8; length as usize];
        file.read_exact(&mut text)
            .map_err(|_| "it is truncated (header)".to_string())?;
        let header: Header =
            serde_json::from_slice(&text).map_err(|e| format!("its header is corrupt ({e})"))?;
        if header.format != FORMAT || header.size != spec.size || header.views != spec.views {
            return Err("it was made for another format, input size or view set".into());
        }
        if header.fingerprint != spec.fingerprint {
            return Err("the source files changed since it was made".into());
        }
        let body_offset = (MAGIC.len() as u64 + 8 + length).div_ceil(ALIGN) * ALIGN;
        let set_bytes = set_bytes(spec);
        let sets: usize = header.sessions.iter().map(|s| s.frames.len()).sum();
        if on_disk != body_offset + (sets * set_bytes) as u64 {
            return Err(format!(
                "it is truncated ({on_disk} bytes for {sets} frame sets of {set_bytes})"
            ));
        }
        let mut next = 0;
        let sessions = header
            .sessions
            .into_iter()
            .map(|s| {
                let first = next;
                next += s.frames.len();
                (s.session, first, s.frames)
            })
            .collect();
        Ok(FrameStore {
            file,
            path: path.to_path_buf(),
            body_offset,
            set_bytes,
            views: spec.views,
            size: spec.size,
            sessions,
        })
    }

    /// True when every frame of `requests` is in the file.
    fn holds(&self, requests: &[FrameRequest]) -> bool {
        requests.iter().all(|r| {
            self.sessions
                .iter()
                .find(|(name, _, _)| *name == r.session)
                .is_some_and(|(_, _, frames)| {
                    r.frames.iter().all(|f| frames.binary_search(f).is_ok())
                })
        })
    }

    /// The row of frame set `frame` of session `session`, if the file holds it.
    pub fn row(&self, session: &str, frame: FrameKey) -> Option<i64> {
        let (_, first, frames) = self.sessions.iter().find(|(name, _, _)| name == session)?;
        frames
            .binary_search(&frame)
            .ok()
            .map(|i| (first + i) as i64)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Bytes of frame data in the file.
    pub fn bytes(&self) -> usize {
        self.sessions.iter().map(|(_, _, f)| f.len()).sum::<usize>() * self.set_bytes
    }

    /// The raw pixels of the frame sets at `rows`, one `[V, 3, S, S]` `u8` block each.
    pub fn read(&self, rows: &[i64]) -> Result<Vec<u8>, BatchError> {
        let mut pixels = vec![0u8; rows.len() * self.set_bytes];
        for (chunk, &row) in pixels.chunks_exact_mut(self.set_bytes).zip(rows) {
            let offset = self.body_offset + row as u64 * self.set_bytes as u64;
            self.file
                .read_exact_at(chunk, offset)
                .map_err(|source| BatchError::CacheIo {
                    path: self.path.clone(),
                    source,
                })?;
        }
        Ok(pixels)
    }

    /// Views per frame set V.
    pub fn views(&self) -> usize {
        self.views
    }

    /// Side S of the square frames.
    pub fn size(&self) -> u32 {
        self.size
    }
}

/// `[N, V, 3, S, S]` floats in [0, 1] on `device` from `N` frame sets of `V` views, `S` = `size`,
/// as u8 bytes in that order (as [`FrameStore::read`] returns them).
pub fn pixels_tensor(pixels: &[u8], [n, views]: [usize; 2], size: u32, device: Device) -> Tensor {
    let s = size as i64;
    Tensor::from_slice(pixels)
        .view([n as i64, views as i64, 3, s, s])
        .to_device(device)
        .to_kind(Kind::Float)
        / 255.0
}

/// Bytes of one `[V, 3, S, S]` frame set.
fn set_bytes(spec: &StoreSpec) -> usize {
    spec.views * 3 * (spec.size as usize).pow(2)
}

/// Requests with sorted, unique frames and one entry per session.
fn normalized(requests: &[FrameRequest]) -> Vec<FrameRequest> {
    let mut merged: Vec<FrameRequest> = Vec::new();
    for r in requests {
        match merged.iter_mut().find(|m| m.session == r.session) {
            Some(m) => m.frames.extend(&r.frames),
            None => merged.push(r.clone()),
        }
    }
    for m in &mut merged {
        m.frames.sort_unstable();
        m.frames.dedup();
    }
    merged
}

/// Writes the cache file of `requests` (already normalized) to `path`, atomically.
fn build(
    path: &Path,
    spec: &StoreSpec,
    requests: &[FrameRequest],
    load: &(dyn Fn(usize, FrameKey) -> Result<Tensor, BatchError> + Sync),
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(), BatchError> {
    let header = Header {
        format: FORMAT,
        size: spec.size,
        views: spec.views,
        fingerprint: spec.fingerprint.clone(),
        sessions: requests.to_vec(),
    };
    let text = serde_json::to_vec(&header).map_err(|e| BatchError::Cache {
        path: path.to_path_buf(),
        problem: e.to_string(),
    })?;
    let written = MAGIC.len() as u64 + 8 + text.len() as u64;
    let padding = (written.div_ceil(ALIGN) * ALIGN - written) as usize;
    let sets: Vec<(usize, FrameKey)> = requests
        .iter()
        .enumerate()
        .flat_map(|(r, request)| request.frames.iter().map(move |&f| (r, f)))
        .collect();
    let expected = set_bytes(spec);
    let mut failure = None;
    files::write_atomic_with(path, |out: &mut BufWriter<File>| {
        out.write_all(MAGIC)?;
        out.write_all(&(text.len() as u64).to_le_bytes())?;
        out.write_all(&text)?;
        out.write_all(&vec![0u8; padding])?;
        let mut done = 0;
        for chunk in sets.chunks(BUILD_CHUNK) {
            let decoded: Vec<Result<Tensor, BatchError>> =
                chunk.par_iter().map(|&(r, f)| load(r, f)).collect();
            for set in decoded {
                let bytes = match set.and_then(|t| set_values(&t, expected, path)) {
                    Ok(bytes) => bytes,
                    Err(error) => {
                        failure = Some(error);
                        return Err(std::io::Error::other("a frame set could not be decoded"));
                    }
                };
                out.write_all(&bytes)?;
                done += 1;
                progress(done, sets.len());
            }
        }
        Ok(())
    })
    .map_err(|e| failure.take().unwrap_or(BatchError::Write(e)))
}

/// The bytes of a `[V, 3, S, S]` u8 frame set, checked to be `expected` long.
fn set_values(set: &Tensor, expected: usize, path: &Path) -> Result<Vec<u8>, BatchError> {
    let values = Vec::<u8>::try_from(set.flatten(0, -1)).map_err(|e| BatchError::Cache {
        path: path.to_path_buf(),
        problem: format!("a frame set did not convert to bytes: {e}"),
    })?;
    if values.len() != expected {
        return Err(BatchError::Cache {
            path: path.to_path_buf(),
            problem: format!(
                "a frame set has {} bytes, expected {expected}",
                values.len()
            ),
        });
    }
    Ok(values)
}

/// The first 16 hex digits of the SHA-256 of `text`.
pub fn short_hash(text: &str) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(text.as_bytes());
    digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(dir: &Path, fingerprint: &str) -> StoreSpec {
        StoreSpec {
            dir: dir.to_path_buf(),
            identity: "dataset x, 4 px, views a,b".into(),
            fingerprint: fingerprint.into(),
            views: 2,
            size: 4,
        }
    }

    /// Frame set (r, (f, k)): every byte is 10 r + f + k.
    fn load(r: usize, (f, k): FrameKey) -> Result<Tensor, BatchError> {
        Ok(Tensor::full(
            [2, 3, 4, 4],
            (10 * r + f + k) as i64,
            (Kind::Uint8, Device::Cpu),
        ))
    }

    fn requests() -> Vec<FrameRequest> {
        vec![
            FrameRequest {
                session: "s1".into(),
                frames: vec![(3, 0), (1, 0), (3, 0), (1, 4)],
            },
            FrameRequest {
                session: "s2".into(),
                frames: vec![(0, 0), (2, 0)],
            },
        ]
    }

    #[test]
    fn frames_come_back_at_their_rows_and_a_second_open_reuses_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let spec = spec(dir.path(), "v1");
        let (cache, status) =
            FrameStore::open_or_build(&spec, &requests(), &load, &mut |_, _| {}).unwrap();
        assert!(matches!(status, StoreStatus::Built(_)));
        let rows = [
            cache.row("s2", (2, 0)).unwrap(),
            cache.row("s1", (1, 0)).unwrap(),
            cache.row("s1", (1, 4)).unwrap(),
        ];
        assert_eq!(cache.row("s1", (2, 0)), None);
        let pixels = cache.read(&rows).unwrap();
        let batch = pixels_tensor(
            &pixels,
            [rows.len(), cache.views()],
            cache.size(),
            Device::Cpu,
        );
        assert_eq!(batch.size(), [3, 2, 3, 4, 4]);
        let byte = |i: i64| batch.double_value(&[i, 1, 2, 3, 3]) * 255.0;
        for (i, want) in [(0, 12.0), (1, 1.0), (2, 5.0)] {
            assert!(
                (byte(i) - want).abs() < 1e-4,
                "row {i}: {} vs {want}",
                byte(i)
            );
        }
        let fewer = &requests()[1..];
        let (_, status) = FrameStore::open_or_build(&spec, fewer, &load, &mut |_, _| {}).unwrap();
        assert_eq!(status, StoreStatus::Reused);
    }

    #[test]
    fn stale_truncated_or_incomplete_files_are_rebuilt() {
        let dir = tempfile::tempdir().unwrap();
        let (cache, _) =
            FrameStore::open_or_build(&spec(dir.path(), "v1"), &requests(), &load, &mut |_, _| {})
                .unwrap();
        let path = cache.path().to_path_buf();
        drop(cache);
        let rebuilt = |fingerprint: &str, requests: &[FrameRequest]| {
            let (cache, status) = FrameStore::open_or_build(
                &spec(dir.path(), fingerprint),
                requests,
                &load,
                &mut |_, _| {},
            )
            .unwrap();
            assert!(cache.row("s1", (3, 0)).is_some());
            match status {
                StoreStatus::Built(reason) => reason,
                StoreStatus::Reused => panic!("reused"),
            }
        };
        assert!(rebuilt("v2", &requests()).contains("source files changed"));
        let length = std::fs::metadata(&path).unwrap().len();
        let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        file.set_len(length - 7).unwrap();
        assert!(rebuilt("v2", &requests()).contains("truncated"));
        std::fs::write(&path, b"BKIND3DFRAMES\n\x05\0\0\0\0\0\0\0{oops").unwrap();
        assert!(rebuilt("v2", &requests()).contains("corrupt"));
        let mut more = requests();
        more[0].frames.push((9, 0));
        assert!(rebuilt("v2", &more).contains("lacks frames"));
        // Only the cache file is left in the folder: no temporaries.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_frame_that_fails_to_decode_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let failing = |r: usize, (f, k): FrameKey| {
            if f == 2 {
                Err(BatchError::Frame {
                    session: "s2".into(),
                    frame: f,
                    source: Box::new(data::DataError::Io {
                        path: "s2/frame-2.png".into(),
                        source: std::io::Error::other("truncated PNG"),
                    }),
                })
            } else {
                load(r, (f, k))
            }
        };
        let error = FrameStore::open_or_build(
            &spec(dir.path(), "v1"),
            &requests(),
            &failing,
            &mut |_, _| {},
        )
        .unwrap_err();
        assert!(error.to_string().contains("truncated PNG"), "{error}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
