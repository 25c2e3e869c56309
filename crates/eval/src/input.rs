//! Finds the per-session files `evaluate` is pointed at: folders holding `<session>.csv`
//! (ground truth) or the files a predictions folder is read from (`predictions::READ_EXTENSIONS`:
//! `<session>.npz`, else `<session>.csv`), or the files themselves (the session is the file
//! stem).

use pose::{read_pose_csv, FormatError, PoseSequence};
use std::path::{Path, PathBuf};

/// A session file that cannot be found or read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A given path that does not exist.
    #[error("{}: no such file or folder", .0.display())]
    NotFound(PathBuf),
    /// A session of the split with no file.
    #[error("session {session:?} has no {role} file: looked for {looked_for}")]
    UnknownSession {
        /// `ground-truth` or `prediction`.
        role: &'static str,
        /// The session.
        session: String,
        /// The candidate paths, listed.
        looked_for: String,
    },
    /// A session found under two of the given paths.
    #[error("session {session:?} has two {role} files: {} and {}", first.display(), second.display())]
    Ambiguous {
        /// `ground-truth` or `prediction`.
        role: &'static str,
        /// The session.
        session: String,
        /// One file.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// The file was found but does not read.
    #[error(transparent)]
    Format(#[from] FormatError),
}

/// The file of `session` among `paths` (folders or files). In a folder the first existing
/// `<session>.<extension>` wins, in the order of `extensions`.
pub fn find_session_file(
    paths: &[PathBuf],
    session: &str,
    extensions: &[&str],
    role: &'static str,
) -> Result<PathBuf, InputError> {
    let mut found: Option<PathBuf> = None;
    let mut looked_for = Vec::new();
    for path in paths {
        let candidate = if path.is_dir() {
            extensions
                .iter()
                .map(|ext| path.join(format!("{session}.{ext}")))
                .inspect(|c| looked_for.push(c.display().to_string()))
                .find(|c| c.is_file())
        } else if path.is_file() {
            looked_for.push(path.display().to_string());
            matches_session(path, session, extensions).then(|| path.clone())
        } else {
            return Err(InputError::NotFound(path.clone()));
        };
        if let Some(candidate) = candidate {
            if let Some(first) = found {
                return Err(InputError::Ambiguous {
                    role,
                    session: session.to_string(),
                    first,
                    second: candidate,
                });
            }
            found = Some(candidate);
        }
    }
    found.ok_or_else(|| InputError::UnknownSession {
        role,
        session: session.to_string(),
        looked_for: if looked_for.is_empty() {
            "(no path given)".to_string()
        } else {
            looked_for.join(", ")
        },
    })
}

fn matches_session(path: &Path, session: &str, extensions: &[&str]) -> bool {
    let stem = path.file_stem().and_then(|s| s.to_str());
    let ext = path.extension().and_then(|s| s.to_str());
    stem == Some(session) && ext.is_some_and(|e| extensions.contains(&e))
}

/// Reads the ground truth of `session`: a pose CSV (`frame`, `<joint>_x/_y/_z`).
pub fn read_truth(paths: &[PathBuf], session: &str) -> Result<PoseSequence, InputError> {
    let file = find_session_file(paths, session, &["csv"], "ground-truth")?;
    Ok(read_pose_csv(&file)?)
}

/// Reads the prediction of `session`: a keypoint `.npz` (preferred when both exist in one
/// folder: full precision) or a pose CSV (anipose pose-3d or ground-truth layout), as
/// `predictions::read_poses` reads them.
pub fn read_prediction(paths: &[PathBuf], session: &str) -> Result<PoseSequence, InputError> {
    let extensions = predictions::READ_EXTENSIONS;
    let file = find_session_file(paths, session, &extensions, "prediction")?;
    Ok(predictions::read_poses(&file)?)
}
