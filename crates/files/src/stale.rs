//! Cleaning up after killed processes, only what is provably theirs: the unfinished files
//! (`.<name>.<pid>.bkind3d-unfinished[.<ext>]`) and staging folders (the same name, holding
//! their command's marker) of processes no longer running, and the previous output a killed
//! swap moved aside (`.<name>.<pid>.bkind3d-previous`): put back when the new one never came,
//! deleted when the new one is in place; and lock files no process holds (a killed one's).

use crate::output::MARKER;
use crate::{WriteError, PREVIOUS_MARKER, TEMPORARY_MARKER};
use std::path::{Path, PathBuf};

/// A leftover's name taken apart.
#[derive(Debug, PartialEq, Eq)]
struct Leftover<'a> {
    /// The name of the output it was for.
    target: &'a str,
    /// The process that made it.
    pid: u32,
    /// An unfinished output (else: a previous one moved aside).
    unfinished: bool,
}

/// Cleans `dir` of what killed processes left (see the module doc); returns what it removed
/// or put back. Leftovers of running processes (another bkind3d at work) are kept.
pub fn remove_stale(dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut cleaned = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| WriteError::new(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(&format!(".{}", crate::lock::LOCK_MARKER)) {
            if crate::lock::remove_if_unheld(&entry.path()) {
                cleaned.push(entry.path());
            }
            continue;
        }
        let Some(leftover) = leftover(&name) else {
            continue;
        };
        if leftover.pid == std::process::id() || process_is_running(leftover.pid) {
            continue;
        }
        let path = entry.path();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        let target = dir.join(leftover.target);
        let result = match (leftover.unfinished, is_dir) {
            (true, false) => std::fs::remove_file(&path),
            (true, true) if path.join(MARKER).is_file() => std::fs::remove_dir_all(&path),
            (false, true) if std::fs::symlink_metadata(&target).is_err() => {
                std::fs::rename(&path, &target)
            }
            (false, true) if path.join(MARKER).is_file() => std::fs::remove_dir_all(&path),
            _ => continue,
        };
        result.map_err(|e| WriteError::new(&path, e))?;
        cleaned.push(path);
    }
    Ok(cleaned)
}

/// What a leftover's name says; `None` for any other name.
fn leftover(name: &str) -> Option<Leftover<'_>> {
    let rest = name.strip_prefix('.')?;
    let (before, unfinished) = match rest.find(&format!(".{TEMPORARY_MARKER}")) {
        Some(at) => (&rest[..at], true),
        None => (rest.strip_suffix(&format!(".{PREVIOUS_MARKER}"))?, false),
    };
    let (target, pid) = before.rsplit_once('.')?;
    Some(Leftover {
        target,
        pid: pid.parse().ok()?,
        unfinished,
    })
}

/// True while process `pid` exists (Linux `/proc`; elsewhere assumed running, so nothing
/// is removed that might be in use).
fn process_is_running(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new(&format!("/proc/{pid}")).exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_give_their_owner() {
        let unfinished = |target, pid| Leftover {
            target,
            pid,
            unfinished: true,
        };
        assert_eq!(
            leftover(".a.csv.123.bkind3d-unfinished"),
            Some(unfinished("a.csv", 123))
        );
        assert_eq!(
            leftover(".overlay.mp4.9.bkind3d-unfinished.mp4"),
            Some(unfinished("overlay.mp4", 9))
        );
        assert_eq!(
            leftover(".report.77.bkind3d-previous"),
            Some(Leftover {
                target: "report",
                pid: 77,
                unfinished: false
            })
        );
        assert_eq!(leftover("a.csv"), None);
        assert_eq!(leftover(".hidden"), None);
        assert_eq!(leftover(".report.bkind3d-lock"), None);
    }

    #[test]
    fn only_the_leftovers_of_dead_processes_go_and_a_moved_aside_output_comes_back() {
        let dir = tempfile::tempdir().unwrap();
        let at = |name: &str| dir.path().join(name);
        // Process ids above the kernel's pid_max (4194304) never run.
        let dead = at(".a.csv.999999999.bkind3d-unfinished");
        let dead_dir = at(".report.999999999.bkind3d-unfinished");
        let unmarked_dir = at(".other.999999999.bkind3d-unfinished");
        let aside = at(".predictions.999999999.bkind3d-previous");
        let live = at(&format!(".b.csv.{}.bkind3d-unfinished", std::process::id()));
        for file in [&dead, &live, &at("a.csv")] {
            std::fs::write(file, "x").unwrap();
        }
        for folder in [&dead_dir, &unmarked_dir, &aside] {
            std::fs::create_dir(folder).unwrap();
        }
        std::fs::write(dead_dir.join(MARKER), "command = report\n").unwrap();
        std::fs::write(aside.join("s01.csv"), "the only copy").unwrap();
        let mut cleaned = remove_stale(dir.path()).unwrap();
        cleaned.sort();
        let mut want = vec![dead.clone(), dead_dir.clone(), aside.clone()];
        want.sort();
        assert_eq!(cleaned, want);
        assert!(live.exists() && at("a.csv").exists() && unmarked_dir.exists());
        // A lock file is removed only when no process holds its lock.
        let held =
            crate::OutputLock::acquire(&at("held"), "predict", crate::Contended::Refuse).unwrap();
        std::fs::write(at(".killed.bkind3d-lock"), "999999999 predict").unwrap();
        assert_eq!(
            remove_stale(dir.path()).unwrap(),
            [at(".killed.bkind3d-lock")]
        );
        assert!(at(".held.bkind3d-lock").exists());
        drop(held);
        assert_eq!(
            std::fs::read_to_string(at("predictions/s01.csv")).unwrap(),
            "the only copy"
        );
    }
}
