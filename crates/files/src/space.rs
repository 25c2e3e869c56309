//! Free space on a file system, to refuse early what cannot be written.

use std::path::Path;

/// Bytes free for an unprivileged writer on the file system of `path` (its nearest existing
/// ancestor); `None` when that is not known.
pub fn free_disk_bytes(path: &Path) -> Option<u128> {
    use std::os::unix::ffi::OsStrExt;
    let absolute = std::path::absolute(path).ok()?;
    let existing = absolute.ancestors().find(|p| p.exists())?;
    let name = std::ffi::CString::new(existing.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs writes only into the struct it is given; the name is NUL-terminated.
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(name.as_ptr(), &mut stat) } != 0 {
        return None;
    }
    Some(u128::from(stat.f_bavail) * u128::from(stat.f_frsize))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_not_made_yet_is_measured_on_its_nearest_existing_folder() {
        let dir = tempfile::tempdir().unwrap();
        let here = free_disk_bytes(dir.path()).unwrap();
        assert!(here > 0);
        let deeper = free_disk_bytes(&dir.path().join("not/made/yet")).unwrap();
        // The same file system, measured a moment apart.
        assert!(deeper.abs_diff(here) < 1 << 30, "{here} against {deeper}");
    }
}
