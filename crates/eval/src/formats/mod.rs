//! Keypoint file formats read and written by `predict` and `evaluate`: pose CSVs (ground-truth
//! layout and anipose's pose-3d layout), NumPy `.npy` / `.npz` archives, and `skeleton.toml`.

pub mod npy;
pub mod npz;
pub mod pose_csv;
pub mod skeleton;

pub use npz::{read_keypoint_archive, write_keypoint_archive, KeypointArchive};
pub use pose_csv::{read_pose3d_csv, read_pose_csv, write_pose3d_csv, write_pose_csv, Pose3d};
pub use skeleton::{read_skeleton, write_skeleton, Skeleton, SkeletonEdge};

use std::fs;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

/// A keypoint file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The file system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// A CSV line that does not parse.
    #[error("{}: line {line}: {problem}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// A file whose content is not what the format requires.
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
}

impl FormatError {
    pub(crate) fn invalid(path: &Path, problem: impl Into<String>) -> FormatError {
        FormatError::Invalid {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }

    pub(crate) fn io(path: &Path, source: io::Error) -> FormatError {
        FormatError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Writes `path` through a temporary file in the same folder, renamed into place once
/// complete, so that readers never see a half-written file.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<fs::File>) -> io::Result<()>,
) -> Result<(), FormatError> {
    let file_name = path
        .file_name()
        .ok_or_else(|| FormatError::invalid(path, "not a file path"))?;
    let mut temporary_name = file_name.to_os_string();
    temporary_name.push(format!(".{}.tmp", std::process::id()));
    let temporary = path.with_file_name(temporary_name);
    let result = (|| {
        let mut out = BufWriter::new(fs::File::create(&temporary)?);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&temporary, path)
    })();
    result.map_err(|e| {
        // The temporary may not exist; the write error is the one to report.
        let _ = fs::remove_file(&temporary);
        FormatError::io(path, e)
    })
}
