//! A folder written under a temporary name beside its target and swapped into place whole.

use crate::{parent_of, WriteError, TEMPORARY_MARKER};
use std::path::{Path, PathBuf};

/// A folder being filled: `.<name>.<pid>.bkind3d-tmp` beside `target`. [`StagedDir::commit`]
/// puts it in place of `target` (replacing an old folder only once the new one is
/// complete); dropped without a commit, it is removed, so a failure leaves `target` as it was.
#[derive(Debug)]
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Creates the staging folder for `target` (and `target`'s parent when missing). What
    /// killed processes left beside it ([`crate::remove_stale`]) and a leftover staging folder
    /// of this process id are cleared first.
    pub fn new(target: &Path) -> Result<StagedDir, WriteError> {
        let parent = parent_of(target);
        std::fs::create_dir_all(parent).map_err(|e| WriteError::new(parent, e))?;
        crate::remove_stale(parent)?;
        let staging = sibling(target, TEMPORARY_MARKER);
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| WriteError::new(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| WriteError::new(&staging, e))?;
        Ok(StagedDir {
            staging,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Swaps the staged folder into place: an existing `target` is moved aside, the staged
    /// folder renamed to `target`, then the old one deleted.
    pub fn commit(mut self) -> Result<PathBuf, WriteError> {
        let old = sibling(&self.target, "bkind3d-old");
        let target = self.target.clone();
        let fail = |path: &Path, e| WriteError::new(path, e);
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| fail(&old, e))?;
        }
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(|e| fail(&target, e))?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(fail(&target, e));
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

    #[test]
    fn a_committed_folder_replaces_the_old_one_whole() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("predictions");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("old.csv"), "old").unwrap();
        let staged = StagedDir::new(&target).unwrap();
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
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("index.html"), "old").unwrap();
        {
            let staged = StagedDir::new(&target).unwrap();
            std::fs::write(staged.path().join("index.html"), "half").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(target.join("index.html")).unwrap(),
            "old"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
