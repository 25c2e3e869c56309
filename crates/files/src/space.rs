//! Free space on a file system, to refuse early what cannot be written: every command that
//! writes much estimates its bytes before work starts and checks them here ([`DiskNeed`]),
//! so that a full disk is one clear refusal instead of a failure midway.

use std::path::{Path, PathBuf};

/// Bytes free for an unprivileged writer on the file system of `path` (its nearest existing
/// ancestor); `None` when that is not known.
pub fn free_disk_bytes(path: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let absolute = std::path::absolute(path).ok()?;
    let existing = absolute.ancestors().find(|p| p.exists())?;
    let name = std::ffi::CString::new(existing.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs writes only into the struct it is given; the name is NUL-terminated.
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(name.as_ptr(), &mut stat) } != 0 {
        return None;
    }
    Some(stat.f_bavail.saturating_mul(stat.f_frsize))
}

/// `bytes` with a binary unit (KiB ... EiB), 3 significant digits.
pub fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// What a command is about to write: where, about how many bytes (an upper-ish estimate made
/// before work starts), what they are and what the user can do to write less.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DiskNeed {
    /// The output path (a folder or file; it need not exist yet).
    pub path: PathBuf,
    /// Bytes it will write, estimated.
    pub bytes: u128,
    /// What they are, e.g. `"2 sessions of keypoints in anipose, npz"`.
    pub what: String,
    /// What to do about it, e.g. `"use fewer --format"`.
    pub advice: String,
}

/// An output that would not fit on its file system, found before anything was written.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{}: {} need about {} of disk, the file system there has {} free: {} (or free some space, \
     or write elsewhere); nothing was written",
    need.path.display(),
    need.what,
    human_bytes(need.bytes),
    human_bytes(u128::from(*free)),
    need.advice
)]
pub struct NoSpace {
    /// What was to be written (boxed: the errors that carry it stay small).
    pub need: Box<DiskNeed>,
    /// Bytes free on the file system of its path.
    pub free: u64,
}

impl DiskNeed {
    /// Refuses when the estimate exceeds the space free on the path's file system (an unknown
    /// free space refuses nothing).
    pub fn check(&self) -> Result<(), NoSpace> {
        self.check_against(free_disk_bytes(&self.path))
    }

    /// Refuses when the estimate exceeds `free` bytes (`None`: not known, refuses nothing).
    pub fn check_against(&self, free: Option<u64>) -> Result<(), NoSpace> {
        match free {
            Some(free) if self.bytes > u128::from(free) => Err(NoSpace {
                need: Box::new(self.clone()),
                free,
            }),
            _ => Ok(()),
        }
    }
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

    #[test]
    fn bytes_read_with_a_binary_unit() {
        assert_eq!(human_bytes(1023), "1023 bytes");
        assert_eq!(human_bytes(1536), "1.5 KiB");
        assert_eq!(human_bytes(3 << 30), "3.0 GiB");
    }

    #[test]
    fn more_than_is_free_is_refused_with_the_path_both_figures_and_the_advice() {
        let need = DiskNeed {
            path: "run/predictions".into(),
            bytes: 3 << 20,
            what: "2 sessions of keypoints".into(),
            advice: "use fewer --format".into(),
        };
        assert_eq!(need.check_against(Some(3 << 20)), Ok(()));
        assert_eq!(need.check_against(None), Ok(()));
        assert!(need.check_against(Some((3 << 20) - 1)).is_err());
        let refused = need.check_against(Some(2 << 20)).unwrap_err();
        assert_eq!(refused.free, 2 << 20);
        assert_eq!(
            refused.to_string(),
            "run/predictions: 2 sessions of keypoints need about 3.0 MiB of disk, the file \
             system there has 2.0 MiB free: use fewer --format (or free some space, or write \
             elsewhere); nothing was written"
        );
        // The file system of a real folder has fewer than 2^100 bytes.
        let dir = tempfile::tempdir().unwrap();
        let huge = DiskNeed {
            path: dir.path().join("out"),
            bytes: 1 << 100,
            ..need
        };
        assert!(huge.check().is_err());
    }
}
