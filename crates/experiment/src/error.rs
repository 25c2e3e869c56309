//! What can go wrong with an experiment: its file, its output folder, its results file, and
//! the child processes it starts. Every message names the file it is about.

use std::path::PathBuf;

/// An experiment that cannot be read, planned, run or tabled.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The experiment file is not valid TOML of the expected shape.
    #[error("{}: {source}", path.display())]
    Toml {
        /// The experiment file.
        path: PathBuf,
        /// What the parser said.
        #[source]
        source: toml::de::Error,
    },
    /// A file holds something that cannot be used (the message says what).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file (or folder) at fault.
        path: PathBuf,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A JSON file (a run's or dataset's record) that does not read or write.
    #[error("{}: {what}{source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What was being done (`a row does not serialize: `), or nothing.
        what: &'static str,
        /// What the JSON parser or encoder said.
        #[source]
        source: serde_json::Error,
    },
    /// A line of a results file is not a result row.
    #[error("{}: line {line}: {source}", path.display())]
    ResultsLine {
        /// The results file.
        path: PathBuf,
        /// Its 1-based line number.
        line: usize,
        /// What the JSON parser said.
        #[source]
        source: serde_json::Error,
    },
    /// An output could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// A child process could not be started.
    #[error("cannot start `{command}`: {source}")]
    Spawn {
        /// The command line, for the message.
        command: String,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
}

impl ExperimentError {
    /// An [`ExperimentError::Json`] about `path`, for `map_err`.
    pub fn json<'a>(
        path: &'a std::path::Path,
        what: &'static str,
    ) -> impl FnOnce(serde_json::Error) -> ExperimentError + 'a {
        move |source| ExperimentError::Json {
            path: path.to_path_buf(),
            what,
            source,
        }
    }

    /// An [`ExperimentError::Invalid`] about `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> ExperimentError {
        ExperimentError::Invalid {
            path: path.into(),
            message: message.into(),
        }
    }
}
