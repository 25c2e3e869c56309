//! A task of a cluster array job: shard I of N of a command's work, named by `--shard I/N`
//! or read from the Slurm array task's variables, and the shards folder the tasks of a
//! sharded command share (`OUT.shards` beside the output OUT: its `plan.json` says how the
//! work was cut, so that every task and the merge cut it alike).
//!
//! The work is cut into [`Chunk`]s of at most a given number of frames of one session,
//! numbered session by session; shard I of N takes the chunks whose number is I modulo N.

use files::lock::{Contended, OutputLock};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Task `index` of `count` (0-based, as Slurm numbers an array `--array=0-(N-1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This task, in `0..count`.
    pub index: usize,
    /// Tasks in all.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N` with 0 <= I < N.
    fn from_str(text: &str) -> Result<Shard, String> {
        let bad = || format!("'{text}' is not a shard I/N with 0 <= I < N (for example 0/4)");
        let (index, count) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = index.trim().parse().map_err(|_| bad())?;
        let count: usize = count.trim().parse().map_err(|_| bad())?;
        (index < count)
            .then_some(Shard { index, count })
            .ok_or_else(bad)
    }
}

impl Shard {
    /// Whether item `number` of the work (chunks, sessions, ..., numbered from 0) is this
    /// shard's: one in every `count`, from `index` (round robin).
    pub fn owns(&self, number: usize) -> bool {
        number % self.count == self.index
    }

    /// This shard's items of `all` (one in every `count`, from `index`), each with its
    /// number in `all`.
    pub fn mine<'a, T>(&self, all: &'a [T]) -> Vec<(usize, &'a T)> {
        all.iter()
            .enumerate()
            .filter(|(number, _)| self.owns(*number))
            .collect()
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`
    /// and `SLURM_ARRAY_TASK_MIN` as `variable` reads them (an array `--array=1-4` is shards
    /// 0/4 .. 3/4); `None` outside an array job, an error for values that do not make a shard.
    pub fn from_slurm(variable: impl Fn(&str) -> Option<String>) -> Option<Result<Shard, String>> {
        let id = variable("SLURM_ARRAY_TASK_ID")?;
        let number = |name: &str, text: Option<String>| -> Result<usize, String> {
            let text =
                text.ok_or_else(|| format!("{name} is not set beside SLURM_ARRAY_TASK_ID"))?;
            text.trim()
                .parse()
                .map_err(|_| format!("{name} is '{text}', not a number"))
        };
        let shard = (|| {
            let id = number("SLURM_ARRAY_TASK_ID", Some(id))?;
            let count = number("SLURM_ARRAY_TASK_COUNT", variable("SLURM_ARRAY_TASK_COUNT"))?;
            let min = match variable("SLURM_ARRAY_TASK_MIN") {
                Some(text) => number("SLURM_ARRAY_TASK_MIN", Some(text))?,
                None => 0,
            };
            let index = id.checked_sub(min).filter(|&i| i < count).ok_or_else(|| {
                format!(
                    "SLURM_ARRAY_TASK_ID {id} is not one of {count} tasks from \
                     SLURM_ARRAY_TASK_MIN {min} (an array with a step is not supported)"
                )
            })?;
            Ok(Shard { index, count })
        })();
        Some(shard)
    }
}

/// Frames `frames` of session `session`: one chunk of a sharded command's work.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// The session's index in the dataset.
    pub session: usize,
    /// The frames (or, for a command that works on some frames only, positions in the list
    /// of those frames).
    pub frames: Range<usize>,
}

/// Every chunk of at most `chunk_frames` (> 0) frames of sessions of `frame_counts` frames,
/// in order.
pub fn chunks(frame_counts: &[usize], chunk_frames: usize) -> Vec<Chunk> {
    frame_counts
        .iter()
        .enumerate()
        .flat_map(|(session, &count)| {
            (0..count).step_by(chunk_frames).map(move |start| Chunk {
                session,
                frames: start..(start + chunk_frames).min(count),
            })
        })
        .collect()
}

/// The shards folder of the output `out`: `OUT.shards` beside it.
pub fn shards_dir(out: &Path) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(".shards");
    files::parent_of(out).join(name)
}

/// The shards folder's record of how the work was cut.
pub const PLAN: &str = "plan.json";

/// What one shard of a sharded command did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardDone {
    /// The shards folder.
    pub dir: PathBuf,
    /// Chunks this shard did now.
    pub done: usize,
    /// Chunks of this shard already there (from an earlier try).
    pub skipped: usize,
    /// This shard's chunks.
    pub mine: usize,
    /// Chunks in all.
    pub total: usize,
}

impl ShardDone {
    /// What shard `shard` did, in a line: its chunks `done` ("predicted", "located") and
    /// how to go on (`merge`: the command that puts the shards together).
    pub fn summary(&self, shard: Shard, done: &str, merge: &str) -> String {
        format!(
            "shard {}/{}: {} chunk(s) {done}, {} already there, of this shard's {} ({} in all) \
             in {}; once every shard is done, {merge}",
            shard.index,
            shard.count,
            self.done,
            self.skipped,
            self.mine,
            self.total,
            self.dir.display()
        )
    }
}

/// The chunk in the file `path` (`None` when there is none); `what` names what a chunk
/// holds in the error when the file is not one.
pub fn read_chunk_file<T: DeserializeOwned>(
    path: &Path,
    what: &str,
) -> Result<Option<T>, ShardsFolderError> {
    let problem = |problem: String| ShardsFolderError::File {
        path: path.to_path_buf(),
        problem,
    };
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(problem(e.to_string())),
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| problem(format!("not a chunk of {what} ({e})")))
}

/// Writes the chunk `chunk` to its file `path` as JSON, atomically (a reader never sees half
/// a chunk; f64 values in the shortest form that reads back exactly).
pub fn write_chunk<T: Serialize>(path: &Path, chunk: &T) -> Result<(), ShardsFolderError> {
    let text = serde_json::to_vec(chunk).map_err(|e| ShardsFolderError::File {
        path: path.to_path_buf(),
        problem: format!("the chunk cannot be written as JSON ({e})"),
    })?;
    files::write_atomic(path, &text).map_err(files::OutputError::from)?;
    Ok(())
}

/// Chunks of a sharded command's work that no shard has done yet, found by a merge.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{}: {missing} of {total} chunks are not {done} yet (the first: session {session}, {unit} \
     {start}-{end}); run the shards that are missing (a shard already done skips its chunks), \
     then merge again",
    dir.display()
)]
pub struct MissingChunks {
    /// The shards folder.
    pub dir: PathBuf,
    /// Chunks missing.
    pub missing: usize,
    /// Chunks in all.
    pub total: usize,
    /// What doing a chunk is called ("predicted", "located").
    pub done: &'static str,
    /// What a chunk's range counts ("frames", "measured frames").
    pub unit: &'static str,
    /// The first missing chunk's session.
    pub session: String,
    /// Its range's start.
    pub start: usize,
    /// One past its end.
    pub end: usize,
}

/// The chunks of `all` (numbered in order) whose file `path(number, chunk)` in the shards
/// folder `dir` is not there, the first named with its session among `sessions`; `None`
/// when every one is. `done` and `unit` word the error ([`MissingChunks`]).
pub fn missing_chunks(
    dir: &Path,
    all: &[Chunk],
    sessions: &[String],
    path: impl Fn(usize, &Chunk) -> PathBuf,
    (done, unit): (&'static str, &'static str),
) -> Option<MissingChunks> {
    let missing: Vec<&Chunk> = all
        .iter()
        .enumerate()
        .filter(|(number, chunk)| !path(*number, chunk).is_file())
        .map(|(_, chunk)| chunk)
        .collect();
    let first = missing.first()?;
    Some(MissingChunks {
        dir: dir.to_path_buf(),
        missing: missing.len(),
        total: all.len(),
        done,
        unit,
        session: sessions[first.session].clone(),
        start: first.frames.start,
        end: first.frames.end,
    })
}

/// A shards folder that could not be made, read or agreed with.
#[derive(Debug, thiserror::Error)]
pub enum ShardsFolderError {
    /// The folder or its plan could not be made or written.
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// The plan is unreadable or says the work was cut otherwise than this task cuts it, or
    /// a chunk file cannot be read or written.
    #[error("{}: {problem}", path.display())]
    File {
        /// The plan or chunk file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
}

/// The plan recorded in the shards folder `dir` (`None` before the first shard).
pub fn read_plan<P: DeserializeOwned>(dir: &Path) -> Result<Option<P>, ShardsFolderError> {
    let path = dir.join(PLAN);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| ShardsFolderError::File {
                path,
                problem: format!("not a shard plan ({e})"),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(ShardsFolderError::File {
            path,
            problem: e.to_string(),
        }),
    }
}

/// Makes the shards folder `dir` of `command` (one concurrent task at a time) and records
/// `plan` in it, or checks that the plan recorded by an earlier task is `plan`; when it is
/// not, the error's problem is `differs(found)`.
pub fn open_shards_folder<P: Serialize + DeserializeOwned + PartialEq>(
    dir: &Path,
    command: &str,
    plan: &P,
    differs: impl FnOnce(&P) -> String,
) -> Result<(), ShardsFolderError> {
    let _lock = OutputLock::acquire(dir, command, Contended::Wait(&mut |_| {}))
        .map_err(files::OutputError::from)?;
    files::output::claim_folder(dir, command)?;
    match read_plan::<P>(dir)? {
        Some(found) if found != *plan => Err(ShardsFolderError::File {
            path: dir.join(PLAN),
            problem: differs(&found),
        }),
        Some(_) => Ok(()),
        None => {
            let text = serde_json::to_vec_pretty(plan).expect("a plan serializes");
            files::write_atomic(&dir.join(PLAN), &text).map_err(files::OutputError::from)?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_every_frame_once() {
        let counts = [2 * 16 + 5, 3, 0, 16];
        let all = chunks(&counts, 16);
        assert_eq!(all.len(), 3 + 1 + 1);
        for (session, &count) in counts.iter().enumerate() {
            let mut next = 0;
            for chunk in all.iter().filter(|c| c.session == session) {
                assert_eq!(chunk.frames.start, next);
                assert!(chunk.frames.len() <= 16 && !chunk.frames.is_empty());
                next = chunk.frames.end;
            }
            assert_eq!(next, count);
        }
        assert_eq!(
            shards_dir(Path::new("run/predictions")),
            Path::new("run/predictions.shards")
        );
    }

    #[test]
    fn the_first_task_s_plan_binds_the_others() {
        let dir = tempfile::tempdir().unwrap();
        let shards = dir.path().join("out.shards");
        assert_eq!(read_plan::<Vec<u32>>(&shards).unwrap(), None);
        open_shards_folder(&shards, "locate", &vec![16u32], |_| unreachable!()).unwrap();
        open_shards_folder(&shards, "locate", &vec![16u32], |_| unreachable!()).unwrap();
        let error = open_shards_folder(&shards, "locate", &vec![32u32], |found| {
            format!("cut into {found:?}")
        })
        .unwrap_err();
        assert!(error.to_string().contains("cut into [16]"), "{error}");
        assert_eq!(read_plan::<Vec<u32>>(&shards).unwrap(), Some(vec![16]));
        let error = open_shards_folder(&shards, "predict", &vec![16u32], |_| unreachable!());
        assert!(error.is_err(), "another command's folder");
        std::fs::write(shards.join(PLAN), "{").unwrap();
        assert!(read_plan::<Vec<u32>>(&shards).is_err());
    }

    #[test]
    fn shards_parse_as_i_of_n() {
        assert_eq!("2/4".parse(), Ok(Shard { index: 2, count: 4 }));
        let shard = Shard { index: 2, count: 4 };
        let owned: Vec<usize> = (0..11).filter(|&n| shard.owns(n)).collect();
        assert_eq!(owned, vec![2, 6, 10]);
        let items: Vec<char> = "abcdefghijk".chars().collect();
        assert_eq!(shard.mine(&items), vec![(2, &'c'), (6, &'g'), (10, &'k')]);
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn slurm_arrays_number_shards_from_their_first_task() {
        let env = |vars: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                vars.iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(Shard::from_slurm(env(&[])), None);
        let zero_based: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(
            Shard::from_slurm(env(zero_based)),
            Some(Ok(Shard { index: 3, count: 4 }))
        );
        let one_based: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(
            Shard::from_slurm(env(one_based)),
            Some(Ok(Shard { index: 0, count: 4 }))
        );
        let stepped: &[(&str, &str)] = &[
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ];
        assert!(Shard::from_slurm(env(stepped)).unwrap().is_err());
        let no_count: &[(&str, &str)] = &[("SLURM_ARRAY_TASK_ID", "0")];
        assert!(Shard::from_slurm(env(no_count)).unwrap().is_err());
    }
}
