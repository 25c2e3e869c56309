//! One writer at a time per run and per output folder: an advisory lock (`flock`, through the
//! `fs4` crate) on `.<name>.bkind3d-lock` beside the folder, held for the command's life.
//! The second command waits for it, or refuses, and says who holds it. The lock file is
//! removed when the lock is given back (a waiter that locked the removed file notices and
//! locks the new one), so that only a killed process leaves one, which the next takes over.

use crate::{parent_of, WriteError};
use fs4::FileExt;
use std::fs::File;
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Who holds a lock: its process and command, as the lock file says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Holder {
    /// The lock file's text: `<pid> <command>`.
    pub text: String,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.text.trim().split_once(' ') {
            Some((pid, command)) => write!(f, "`bkind3d {command}` (process {pid})"),
            None => f.write_str("another bkind3d"),
        }
    }
}

/// A lock that another process holds (the second writer refusing).
#[derive(Debug, thiserror::Error)]
#[error("{}: in use by {holder}; wait for it to end, then try again", path.display())]
pub struct Busy {
    /// The run or folder locked.
    pub path: PathBuf,
    /// Who holds it.
    pub holder: Holder,
}

/// Why a lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds it (and the caller asked not to wait).
    #[error(transparent)]
    Busy(#[from] Busy),
    /// The lock file could not be made or locked.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// What to do when another process holds the lock.
pub enum Contended<'a> {
    /// Refuse with [`Busy`].
    Refuse,
    /// Wait for it, after telling `notice` who holds it.
    Wait(&'a mut dyn FnMut(&Busy)),
}

/// An exclusive lock on a run or output folder, held until dropped.
#[derive(Debug)]
pub struct OutputLock {
    file: File,
    path: PathBuf,
}

/// Marker at the end of every lock file's name.
pub const LOCK_MARKER: &str = "bkind3d-lock";

/// `.<name>.bkind3d-lock` beside `target`.
pub fn lock_path(target: &Path) -> PathBuf {
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    parent_of(target).join(format!(".{name}.{LOCK_MARKER}"))
}

/// Removes the lock file `path` when no process holds its lock (one left by a killed
/// process), as a holder does when it lets go; returns whether it did. The file locked must
/// still be the one at `path` (a holder may have removed it, and another made a new one, since
/// it was opened); while it is locked here, no one else removes it.
pub fn remove_if_unheld(path: &Path) -> bool {
    let Ok(file) = File::options().read(true).write(true).open(path) else {
        return false;
    };
    if FileExt::try_lock(&file).is_err() {
        return false;
    }
    let removed = same_file(&file, path) && std::fs::remove_file(path).is_ok();
    let _ = FileExt::unlock(&file);
    removed
}

impl OutputLock {
    /// Locks `target` (which need not exist; its parent folder is made) for `command`.
    pub fn acquire(
        target: &Path,
        command: &str,
        mut contended: Contended,
    ) -> Result<OutputLock, LockError> {
        let path = lock_path(target);
        let parent = parent_of(&path);
        std::fs::create_dir_all(parent).map_err(|e| WriteError::new(parent, e))?;
        let fail = |e| WriteError::new(&path, e);
        loop {
            let mut file = File::options()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(fail)?;
            match FileExt::try_lock(&file) {
                Ok(()) => {}
                Err(fs4::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = file.read_to_string(&mut text);
                    let busy = Busy {
                        path: target.to_path_buf(),
                        holder: Holder { text },
                    };
                    match &mut contended {
                        Contended::Refuse => return Err(busy.into()),
                        Contended::Wait(notice) => notice(&busy),
                    }
                    FileExt::lock(&file).map_err(fail)?;
                }
                Err(fs4::TryLockError::Error(e)) => return Err(fail(e).into()),
            }
            // The holder before may have removed the file it locked: lock the one there now.
            if !same_file(&file, &path) {
                continue;
            }
            file.set_len(0).map_err(fail)?;
            file.rewind().map_err(fail)?;
            write!(file, "{} {command}", std::process::id()).map_err(fail)?;
            return Ok(OutputLock { file, path });
        }
    }
}

/// Whether the open `file` is the one at `path` now.
fn same_file(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(open), Ok(now)) => open.ino() == now.ino() && open.dev() == now.dev(),
        _ => false,
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        let _ = FileExt::unlock(&self.file);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_or_waits_and_the_file_goes_with_the_lock() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run");
        let first = OutputLock::acquire(&run, "train", Contended::Refuse).unwrap();
        let busy = OutputLock::acquire(&run, "train", Contended::Refuse).unwrap_err();
        let text = busy.to_string();
        assert!(text.contains("`bkind3d train` (process"), "{text}");
        assert!(text.contains("run"), "{text}");
        let waiter = std::thread::spawn(move || {
            let mut told = 0;
            let lock = OutputLock::acquire(&run, "train", Contended::Wait(&mut |_| told += 1));
            (lock.is_ok(), told)
        });
        std::thread::sleep(std::time::Duration::from_millis(100));
        drop(first);
        assert_eq!(waiter.join().unwrap(), (true, 1));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
