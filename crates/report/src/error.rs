//! Why a run could not be scored or reported.

use std::path::PathBuf;

/// A run that could not be scored or reported, with the file or session at fault.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The page could not be drawn or written.
    #[error(transparent)]
    Page(#[from] crate::page::ReportPageError),
    /// The dataset could not be read.
    #[error(transparent)]
    Data(#[from] data::DataError),
    /// A predictions file could not be read.
    #[error(transparent)]
    Format(#[from] pose::FormatError),
    /// The protocol refused the inputs.
    #[error("evaluating on {dataset}: {source}")]
    Eval {
        /// The dataset folder.
        dataset: PathBuf,
        /// What the protocol said.
        #[source]
        source: Box<eval::EvalError>,
    },
    /// The run folder could not be read.
    #[error(transparent)]
    Run(#[from] run::RunConfigError),
    /// The dataset has no train/test split to evaluate with.
    #[error("{}: no train/test split to evaluate with (split.toml)", dataset.display())]
    NoSplit {
        /// The dataset folder.
        dataset: PathBuf,
    },
    /// The split names no session for a part that scoring needs.
    #[error("{}: {} names no {part} session", dataset.display(), data::project::SPLIT)]
    EmptySplitPart {
        /// The dataset folder.
        dataset: PathBuf,
        /// `train` or `test`.
        part: &'static str,
    },
    /// The split names a session the dataset does not have.
    #[error("{}: the split names session {session}, which it does not have", dataset.display())]
    UnknownSession {
        /// The dataset folder.
        dataset: PathBuf,
        /// The session.
        session: String,
    },
    /// A session of the split has no ground truth.
    #[error("{}: session {session} has no ground truth", dataset.display())]
    NoGroundTruth {
        /// The dataset folder.
        dataset: PathBuf,
        /// The session.
        session: String,
    },
    /// A session of the split has no prediction.
    #[error("no prediction for session {0}")]
    NoPrediction(String),
    /// The output folder is not one the report may replace (checked before any work).
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// Stopped by the caller (Ctrl-C, SIGTERM) before the page was in place; nothing written.
    #[error("interrupted")]
    Interrupted,
}
