//! Why a run could not be scored or reported.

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
        dataset: String,
        /// What the protocol said.
        #[source]
        source: Box<eval::EvalError>,
    },
    /// The run folder could not be read.
    #[error(transparent)]
    Run(#[from] run::RunConfigError),
    /// Something the scoring or the report needs is not there.
    #[error("{0}")]
    Missing(String),
    /// The output folder is not one the report may replace (checked before any work).
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// Stopped by the caller (Ctrl-C, SIGTERM) before the page was in place; nothing written.
    #[error("interrupted")]
    Interrupted,
}
