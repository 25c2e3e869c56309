//! Cleaning up after killed processes: the temporaries and staging folders they left.

use crate::{WriteError, TEMPORARY_MARKER};
use std::path::{Path, PathBuf};

/// Removes the temporaries (`.<name>.<pid>.bkind3d-tmp[.<ext>]`) and half-swapped folders
/// (`.<name>.<pid>.bkind3d-old`) in `dir` whose process is no longer running; returns what
/// it removed. Those of running processes (another bkind3d at work) are kept.
pub fn remove_stale(dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut removed = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| WriteError::new(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = owner_pid(&name) else {
            continue;
        };
        if pid == std::process::id() || process_is_running(pid) {
            continue;
        }
        let path = entry.path();
        let result = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        result.map_err(|e| WriteError::new(&path, e))?;
        removed.push(path);
    }
    Ok(removed)
}

/// The process id in a temporary's name, `None` for any other name.
fn owner_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let marker = [TEMPORARY_MARKER, "bkind3d-old"]
        .iter()
        .find_map(|m| rest.find(&format!(".{m}")))?;
    let before = &rest[..marker];
    let (_, pid) = before.rsplit_once('.')?;
    pid.parse().ok()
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
        assert_eq!(owner_pid(".a.csv.123.bkind3d-tmp"), Some(123));
        assert_eq!(owner_pid(".overlay.mp4.9.bkind3d-tmp.mp4"), Some(9));
        assert_eq!(owner_pid(".report.77.bkind3d-old"), Some(77));
        assert_eq!(owner_pid("a.csv"), None);
        assert_eq!(owner_pid(".hidden"), None);
    }

    #[test]
    fn only_the_leftovers_of_dead_processes_go() {
        let dir = tempfile::tempdir().unwrap();
        // Process ids above the kernel's pid_max (4194304) never run.
        let dead = dir.path().join(".a.csv.999999999.bkind3d-tmp");
        let dead_dir = dir.path().join(".report.999999999.bkind3d-tmp");
        let live = dir
            .path()
            .join(format!(".b.csv.{}.bkind3d-tmp", std::process::id()));
        let keep = dir.path().join("a.csv");
        for file in [&dead, &live, &keep] {
            std::fs::write(file, "x").unwrap();
        }
        std::fs::create_dir(&dead_dir).unwrap();
        let mut removed = remove_stale(dir.path()).unwrap();
        removed.sort();
        let mut want = vec![dead.clone(), dead_dir.clone()];
        want.sort();
        assert_eq!(removed, want);
        assert!(live.exists() && keep.exists());
    }
}
