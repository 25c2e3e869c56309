//! Atomic output for bkind3d: every file and folder the project writes goes through here, so
//! that a reader (or a later run) never sees a half-written file under its final name.
//!
//! - [`write_atomic`] / [`write_atomic_with`]: a file written to a temporary beside it,
//!   flushed to disk (`fsync`), then renamed into place;
//! - [`StagedDir`]: a folder filled under a temporary name, then swapped into place whole
//!   (the old folder, if any, is replaced only once the new one is complete);
//! - [`output`]: the one output rule: a command writes only into a folder it made (its
//!   [`output::MARKER`] says so) or an empty one, and never replaces a path of another kind
//!   (a file, link, pipe or device; [`check_replaceable_file`]);
//! - [`OutputLock`]: one writer at a time per run and per output folder;
//! - [`remove_stale`]: what a killed process provably left behind, cleaned on the next run;
//! - [`DiskNeed`]: an output's estimated bytes against the free space, checked before work
//!   starts.
//!
//! ```
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("poses.csv");
//! files::write_atomic(&path, b"frame,kp00_x\n").unwrap();
//! assert_eq!(std::fs::read(&path).unwrap(), b"frame,kp00_x\n");
//! // No temporary is left beside it.
//! assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
//! ```

#![warn(missing_docs)]

mod kind;
pub mod lock;
pub mod output;
mod space;
mod staged;
mod stale;

pub use kind::{check_replaceable_file, path_kind, NotAFile, PathKind};
pub use lock::{Busy, Contended, LockError, OutputLock};
pub use output::OutputError;
pub use space::{free_disk_bytes, human_bytes, DiskNeed, NoSpace};
pub use staged::StagedDir;
pub use stale::remove_stale;

use std::ffi::OsString;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file or folder that could not be written, with the path it was for.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    /// The final path of the output.
    pub path: PathBuf,
    /// What the operating system said.
    #[source]
    pub source: io::Error,
}

impl WriteError {
    /// The error of `path` failing with `source`.
    pub fn new(path: &Path, source: io::Error) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Marker in the names of every unfinished output this crate makes (files and staging
/// folders): `.<name>.<pid>.bkind3d-unfinished`.
pub const TEMPORARY_MARKER: &str = "bkind3d-unfinished";

/// Marker in the name of an old output folder moved aside while its replacement is swapped
/// in: `.<name>.<pid>.bkind3d-previous`.
pub const PREVIOUS_MARKER: &str = "bkind3d-previous";

/// The temporary beside `path` that this process writes before renaming it to `path`:
/// `.<file name>.<pid>.bkind3d-unfinished` in the same folder (so the rename never crosses
/// file systems). A name ending in an extension keeps it last
/// (`.<name>.<pid>.bkind3d-unfinished.mp4`), for tools such as ffmpeg that choose the format
/// by extension.
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default();
    let mut temporary = OsString::from(".");
    temporary.push(name);
    temporary.push(format!(".{}.{TEMPORARY_MARKER}", std::process::id()));
    if let Some(extension) = path.extension() {
        temporary.push(".");
        temporary.push(extension);
    }
    path.with_file_name(temporary)
}

/// Makes a finished temporary the file `path`: flushes it to disk, renames it into place and
/// flushes the folder entry. On failure (and when `path` is something other than a regular
/// file, which a rename would destroy) the temporary is removed.
pub fn commit(temporary: &Path, path: &Path) -> Result<(), WriteError> {
    let result = check_replaceable_file(path)
        .and_then(|()| File::open(temporary))
        .and_then(|file| file.sync_all())
        .and_then(|()| std::fs::rename(temporary, path))
        .map(|()| sync_parent(path));
    result.map_err(|source| {
        let _ = std::fs::remove_file(temporary);
        WriteError::new(path, source)
    })
}

/// Writes `bytes` to `path` atomically: a temporary beside it, `fsync`, then rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic_with(path, |out| out.write_all(bytes))
}

/// Writes `path` atomically through a buffered writer: `write` fills the temporary, which
/// is then flushed to disk and renamed into place. When `write` fails, nothing is left.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<(), WriteError> {
    if path.file_name().is_none() {
        return Err(WriteError::new(
            path,
            io::Error::new(io::ErrorKind::InvalidInput, "not a file path"),
        ));
    }
    check_replaceable_file(path).map_err(|e| WriteError::new(path, e))?;
    let temporary = temporary_path(path);
    let written = File::create(&temporary).and_then(|file| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()
    });
    if let Err(source) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(WriteError::new(path, source));
    }
    commit(&temporary, path)
}

/// Flushes the folder holding `path`, so a rename into it survives a power cut (best
/// effort: some file systems refuse to open folders for syncing).
fn sync_parent(path: &Path) {
    let parent = parent_of(path);
    if let Ok(dir) = File::open(parent) {
        let _ = dir.sync_all();
    }
}

/// The folder holding `path` (`.` for a bare file name).
pub fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_neither_file_nor_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, "old").unwrap();
        let error = write_atomic_with(&path, |out| {
            out.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(error.to_string().contains("out.txt"), "{error}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_temporary_keeps_the_extension_last_and_is_hidden() {
        let t = temporary_path(Path::new("/x/overlay.mp4"));
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(".overlay.mp4."), "{name}");
        assert!(name.ends_with(&format!("{TEMPORARY_MARKER}.mp4")), "{name}");
        assert_eq!(t.parent(), Some(Path::new("/x")));
    }

    #[test]
    fn a_link_or_a_pipe_in_the_way_is_left_as_it_is() {
        let dir = tempfile::tempdir().unwrap();
        let mine = dir.path().join("mine.csv");
        std::fs::write(&mine, "mine").unwrap();
        let link = dir.path().join("out.csv");
        std::os::unix::fs::symlink(&mine, &link).unwrap();
        let error = write_atomic(&link, b"new").unwrap_err();
        assert!(error.to_string().contains("symbolic link"), "{error}");
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&mine).unwrap(), "mine");
        assert!(write_atomic(Path::new("/dev/null"), b"x").is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn a_folder_path_is_refused() {
        assert!(write_atomic(Path::new("/"), b"x").is_err());
    }
}
