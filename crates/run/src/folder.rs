//! Whether a folder may become a new run: nothing there, an empty folder, or a run of
//! `bkind3d train` that never saved a checkpoint (a failed start, which a corrected `train`
//! starts again); never a folder of other files, another command's output, or a run with
//! training to lose. And undoing a start that failed before its first step.

use crate::RunPaths;
use files::output::{check_writable, Found, OutputError};
use std::path::{Path, PathBuf};

/// The command whose marker a run folder carries.
pub const TRAIN: &str = "train";

/// Why a folder cannot become a new run.
#[derive(Debug, thiserror::Error)]
pub enum RunFolderError {
    /// The folder holds a run with training done.
    #[error("{}: already holds a run ({what}); resume it with --resume or choose another --out", path.display())]
    HoldsRun {
        /// The run folder.
        path: PathBuf,
        /// How far it got (`trained to the end`, `checkpoint at step N`).
        what: String,
    },
    /// The folder is not a run and not empty, or not a folder.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file of a failed start could not be removed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
}

/// What a new run finds in its folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewRun {
    /// No folder: the run creates it.
    Fresh,
    /// An empty folder, or a run that never saved a checkpoint (its files are replaced).
    Reused,
}

/// Checks that `root` may become a new run (see the module doc); nothing is changed.
pub fn check_new_run(root: &Path) -> Result<NewRun, RunFolderError> {
    let paths = RunPaths::new(root);
    let found = match check_writable(root, TRAIN) {
        // A run made before runs carried a marker: its config.toml says what it is.
        Err(OutputError::Foreign { .. }) if paths.config.is_file() => {
            Found::Own(files::output::Marker {
                command: TRAIN.into(),
                files: Default::default(),
            })
        }
        found => found?,
    };
    match found {
        Found::Nothing => Ok(NewRun::Fresh),
        Found::Empty => Ok(NewRun::Reused),
        Found::Own(_) => {
            let what = if paths.final_sidecar().exists() {
                Some("trained to the end".to_string())
            } else if has_checkpoints(&paths.checkpoints) {
                Some("with checkpoints".to_string())
            } else {
                None
            };
            match what {
                Some(what) => Err(RunFolderError::HoldsRun {
                    path: root.to_path_buf(),
                    what,
                }),
                None => Ok(NewRun::Reused),
            }
        }
    }
}

/// True when `checkpoints` holds any checkpoint file (finished or not).
fn has_checkpoints(checkpoints: &Path) -> bool {
    std::fs::read_dir(checkpoints).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with("step-"))
    })
}

/// Makes `root` a run folder: created with its marker, the files of a failed start that was
/// there (`config.toml`, `metrics.jsonl`) removed.
pub fn make_run_folder(root: &Path) -> Result<(), RunFolderError> {
    let paths = RunPaths::new(root);
    for file in [&paths.config, &paths.metrics] {
        match std::fs::remove_file(file) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(RunFolderError::Io {
                    path: file.clone(),
                    source: e,
                })
            }
            _ => {}
        }
    }
    files::output::claim_folder(root, TRAIN)?;
    std::fs::create_dir_all(&paths.checkpoints).map_err(|source| RunFolderError::Io {
        path: paths.checkpoints.clone(),
        source,
    })
}

/// Undoes [`make_run_folder`] after a start that failed before its first step: its files go,
/// and the folder too when the start created it (`fresh`) and nothing else is in it.
pub fn undo_run_folder(root: &Path, fresh: bool) {
    let paths = RunPaths::new(root);
    for file in [&paths.config, &paths.metrics] {
        let _ = std::fs::remove_file(file);
    }
    let _ = std::fs::remove_dir(&paths.checkpoints);
    if fresh {
        let _ = std::fs::remove_file(root.join(files::output::MARKER));
        let _ = std::fs::remove_dir(root);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_start_may_be_started_again_but_not_a_run_with_training_done() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run");
        assert_eq!(check_new_run(&run).unwrap(), NewRun::Fresh);
        make_run_folder(&run).unwrap();
        std::fs::write(run.join("config.toml"), "failed start").unwrap();
        assert_eq!(check_new_run(&run).unwrap(), NewRun::Reused);
        std::fs::write(run.join("checkpoints/step-000002.json"), "{}").unwrap();
        let error = check_new_run(&run).unwrap_err();
        assert!(error.to_string().contains("already holds a run"), "{error}");
        undo_run_folder(&run, true);
        assert!(run.exists(), "a folder with a checkpoint is never removed");

        let dataset = dir.path().join("dataset");
        std::fs::create_dir(&dataset).unwrap();
        std::fs::write(dataset.join("split.toml"), "mine").unwrap();
        let error = check_new_run(&dataset).unwrap_err();
        assert!(
            error.to_string().contains("folder of other files"),
            "{error}"
        );

        let fresh = dir.path().join("fresh");
        make_run_folder(&fresh).unwrap();
        undo_run_folder(&fresh, true);
        assert!(!fresh.exists());
    }
}
