//! A folder written under a temporary name beside its target and swapped into place whole,
//! under the output rule ([`crate::output`]) and the folder's lock ([`crate::OutputLock`]).

use crate::output::{check_replaceable, Marker, OutputError};
use crate::{parent_of, Contended, OutputLock, WriteError, PREVIOUS_MARKER, TEMPORARY_MARKER};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A folder being filled: `.<name>.<pid>.bkind3d-unfinished` beside `target`.
/// [`StagedDir::commit`] puts it in place of `target` (replacing an old folder only once the
/// new one is complete); dropped without a commit, it is removed, so a failure leaves `target`
/// as it was. The target's lock is held from [`StagedDir::new`] to the commit or the drop.
#[derive(Debug)]
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    command: String,
    committed: bool,
    _lock: OutputLock,
}

impl StagedDir {
    /// Locks `target` for `command` (waiting for another writer, with a note on stderr),
    /// checks that `command` may replace it ([`check_replaceable`]) and creates the staging
    /// folder (and `target`'s parent when missing). What killed processes provably left beside
    /// it ([`crate::remove_stale`]) is cleared first.
    pub fn new(target: &Path, command: &str) -> Result<StagedDir, OutputError> {
        // Refused before the lock too, so that no lock file is made beside a path that is not
        // the command's (a device node, another command's folder).
        check_replaceable(target, command)?;
        let lock = OutputLock::acquire(
            target,
            command,
            Contended::Wait(&mut |busy| eprintln!("waiting: {busy}")),
        )?;
        let parent = parent_of(target);
        crate::remove_stale(parent)?;
        check_replaceable(target, command)?;
        let staging = sibling(target, TEMPORARY_MARKER);
        std::fs::create_dir(&staging).map_err(|e| WriteError::new(&staging, e))?;
        let staged = StagedDir {
            staging,
            target: target.to_path_buf(),
            command: command.to_string(),
            committed: false,
            _lock: lock,
        };
        Marker {
            command: command.to_string(),
            files: BTreeSet::new(),
        }
        .write(&staged.staging)?;
        Ok(staged)
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Swaps the staged folder into place: the target is checked again, the marker listing
    /// every file written, an existing `target` moved aside, the staged folder renamed to
    /// `target`, then the old one deleted.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        check_replaceable(&self.target, &self.command)?;
        Marker::listing(&self.staging, &self.command)?.write(&self.staging)?;
        let old = sibling(&self.target, PREVIOUS_MARKER);
        let target = self.target.clone();
        let fail = |path: &Path, e| WriteError::new(path, e);
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(|e| fail(&target, e))?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(fail(&target, e).into());
        }
        self.committed = true;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(|e| fail(&old, e))?;
        }
        Ok(target)
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// `.<name>.<pid>.<marker>` beside `target`.
fn sibling(target: &Path, marker: &str) -> PathBuf {
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    parent_of(target).join(format!(".{name}.{}.{marker}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn made_by(target: &Path, command: &str, file: &str) {
        let staged = StagedDir::new(target, command).unwrap();
        std::fs::write(staged.path().join(file), file).unwrap();
        staged.commit().unwrap();
    }

    #[test]
    fn a_committed_folder_replaces_the_old_one_whole() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("predictions");
        made_by(&target, "predict", "old.csv");
        let staged = StagedDir::new(&target, "predict").unwrap();
        std::fs::write(staged.path().join("new.csv"), "new").unwrap();
        assert!(
            target.join("old.csv").exists(),
            "untouched until the commit"
        );
        staged.commit().unwrap();
        assert!(!target.join("old.csv").exists());
        assert_eq!(
            std::fs::read_to_string(target.join("new.csv")).unwrap(),
            "new"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_dropped_folder_leaves_the_target_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("report");
        made_by(&target, "report", "index.html");
        {
            let staged = StagedDir::new(&target, "report").unwrap();
            std::fs::write(staged.path().join("index.html"), "half").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(target.join("index.html")).unwrap(),
            "index.html"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn what_is_not_its_own_is_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let dataset = dir.path().join("dataset");
        std::fs::create_dir(&dataset).unwrap();
        std::fs::write(dataset.join("config.toml"), "user's").unwrap();
        let notes = dir.path().join("notes.txt");
        std::fs::write(&notes, "user's").unwrap();
        let run = dir.path().join("predictions");
        made_by(&run, "predict", "s01.csv");
        std::fs::write(run.join("mine.txt"), "user's").unwrap();
        for (target, says) in [
            (&dataset, "folder of other files"),
            (&notes, "is a regular file"),
            (&run, "mine.txt"),
        ] {
            let error = StagedDir::new(target, "predict").unwrap_err();
            assert!(error.to_string().contains(says), "{error}");
        }
        assert_eq!(
            std::fs::read_to_string(dataset.join("config.toml")).unwrap(),
            "user's"
        );
        assert_eq!(std::fs::read_to_string(&notes).unwrap(), "user's");
        let mut names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(names, ["dataset", "notes.txt", "predictions"]);
    }
}
