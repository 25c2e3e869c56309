//! The one error type of the data crate (and of the `synth` and `locate` crates built on it):
//! every variant names the file or input that was wrong, and keeps the error it comes from
//! (`std::error::Error::source`) where there is one.

use geometry::units::UnitMismatch;
use geometry::CalibError;
use std::path::PathBuf;

/// What went wrong while generating, writing or reading a dataset.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A file or folder could not be read, written, created or renamed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written (atomically: nothing half-written is left).
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// An output folder the command may not write (another's files, a file in the way).
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// A TOML file parses but does not hold what it should (a missing section, a bad value).
    #[error("{path}: invalid TOML: {message}")]
    Toml {
        /// The file (or, for skeletons given by name, the name).
        path: PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A TOML file that does not parse, or lacks or mistypes a field (an unknown length unit
    /// too).
    #[error("{path}: invalid TOML: {source}")]
    TomlSyntax {
        /// The file (or, for skeletons given by name, the name).
        path: PathBuf,
        /// The parser's error, with the line and key.
        #[source]
        source: toml::de::Error,
    },
    /// A value could not be written as TOML.
    #[error("{path}: invalid TOML: {source}")]
    TomlEncode {
        /// The file it was for.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: toml::ser::Error,
    },
    /// An anipose `config.toml` whose `[triangulation] cam_regex` is not a regular expression.
    #[error("{path}: invalid TOML: [triangulation] cam_regex {pattern:?}: {source}")]
    CamRegex {
        /// The `config.toml`.
        path: PathBuf,
        /// The pattern as written.
        pattern: String,
        /// Why it does not compile.
        #[source]
        source: regex::Error,
    },
    /// A skeleton description is inconsistent (cycle, unknown parent, bad limits, ...).
    #[error("skeleton {source_name}: {message}")]
    Skeleton {
        /// The skeleton's name or file.
        source_name: String,
        /// What is inconsistent.
        message: String,
    },
    /// A skeleton name that is neither built in nor an existing file.
    #[error("unknown skeleton `{0}`: use `rodent`, `human` or the path of a skeleton TOML file")]
    UnknownSkeleton(String),
    /// A setting (of the generator, the localiser, the reader) is out of range or unknown.
    #[error("invalid setting: {problem}")]
    Setting {
        /// The setting at fault, named as its option or field is (`sessions`, `work_size`).
        setting: &'static str,
        /// What is wrong with it and what it may be, naming it.
        problem: String,
    },
    /// A session's recording does not allow the work asked of it (too few frames or views,
    /// frames of another size than their calibration's).
    #[error("session {session}: {problem}")]
    Session {
        /// The session's name.
        session: String,
        /// What does not fit.
        problem: String,
    },
    /// An output folder already exists and was not to be replaced.
    #[error("{} already exists (choose another folder, or allow overwriting: `--force`)", .0.display())]
    OutputExists(PathBuf),
    /// A program the work needs is not on `PATH`.
    #[error("{needed_for} needs the `{tool}` binary on PATH (e.g. `apt-get install ffmpeg`)")]
    ToolNotOnPath {
        /// `ffmpeg` or `ffprobe`.
        tool: &'static str,
        /// What needs it.
        needed_for: &'static str,
    },
    /// A value that cannot be written to its file as it is (a name with a line break, columns
    /// of different lengths).
    #[error("{}: {problem}", path.display())]
    Unwritable {
        /// The file it was for.
        path: PathBuf,
        /// What is wrong with the value.
        problem: String,
    },
    /// An image could not be decoded or encoded.
    #[error("{path}: {source}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// The codec's error.
        #[source]
        source: image::ImageError,
    },
    /// A calibration file could not be read or written.
    #[error("{path}: calibration: {source}")]
    Calibration {
        /// The calibration file.
        path: PathBuf,
        /// The reader's or writer's error (it names the section and field).
        #[source]
        source: CalibError,
    },
    /// A calibration file was read, but what it holds does not fit the recording (too few
    /// cameras, a camera without video, another aspect ratio, missing MAT variables).
    #[error("{path}: calibration: {message}")]
    CalibrationContent {
        /// The calibration file.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// The calibration's unit of length does not fit the scene's (a calibration in metres
    /// against a scene in millimetres, say): reported, never used.
    #[error("{calibration}: calibration: {source} (the scene is in {scene})")]
    Units {
        /// The calibration file.
        calibration: PathBuf,
        /// The scene's unit, where it comes from, and its cube side.
        scene: String,
        /// Which units disagree, and how.
        #[source]
        source: UnitMismatch,
    },
    /// A ground-truth CSV or split file is malformed or could not be written.
    #[error(transparent)]
    PoseFile(#[from] pose::FormatError),
    /// The dataset folder does not have the expected layout or contents.
    #[error("{path}: {message}")]
    Layout {
        /// The file or folder.
        path: PathBuf,
        /// What was expected and what was found.
        message: String,
    },
    /// An HDF5 file (Human3.6M `annot.h5`) could not be read.
    #[cfg(feature = "h36m")]
    #[error("{path}: {what}: {source}")]
    Hdf5 {
        /// The file.
        path: PathBuf,
        /// What was being read (`cannot read as HDF5`, a dataset's key).
        what: String,
        /// The HDF5 library's error.
        #[source]
        source: hdf5::Error,
    },
    /// A frame was requested that the session does not have.
    #[error("session {session}: no frame {frame} for view {view} (it has {frame_count} frames, {views} views)")]
    FrameOutOfRange {
        /// The session's name.
        session: String,
        /// The view asked for (rig order).
        view: usize,
        /// The frame asked for.
        frame: usize,
        /// Frames the session has.
        frame_count: usize,
        /// Views the session has.
        views: usize,
    },
    /// Decoding or encoding a video failed (ffmpeg returning an error, a corrupt file).
    #[error("video {path}: {message}")]
    Video {
        /// The video file.
        path: PathBuf,
        /// What failed, with what ffmpeg said.
        message: String,
    },
    /// Talking to ffmpeg about a video failed (reading its output, waiting for it).
    #[error("video {path}: {what}: {source}")]
    VideoIo {
        /// The video file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// `ffmpeg` or `ffprobe` could not be started.
    #[error("video {path}: cannot run {tool} ({source}); install ffmpeg (e.g. `apt-get install ffmpeg`)")]
    ToolMissing {
        /// The video file it was for.
        path: PathBuf,
        /// `ffmpeg` or `ffprobe`.
        tool: &'static str,
        /// Why it could not be started.
        #[source]
        source: std::io::Error,
    },
    /// `ffprobe` printed something that is not the JSON asked for.
    #[error("video {path}: unexpected ffprobe output: {source}")]
    ProbeOutput {
        /// The video file.
        path: PathBuf,
        /// The JSON parser's error.
        #[source]
        source: serde_json::Error,
    },
}

impl DataError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> DataError {
        DataError::Io {
            path: path.into(),
            source,
        }
    }

    /// The setting `setting` is wrong as `problem` says.
    pub fn setting(setting: &'static str, problem: impl Into<String>) -> DataError {
        DataError::Setting {
            setting,
            problem: problem.into(),
        }
    }

    /// Session `session` does not allow the work, as `problem` says.
    pub fn session(session: &str, problem: impl Into<String>) -> DataError {
        DataError::Session {
            session: session.to_string(),
            problem: problem.into(),
        }
    }

    /// A layout problem at `path`.
    pub fn layout(path: impl Into<PathBuf>, message: impl Into<String>) -> DataError {
        DataError::Layout {
            path: path.into(),
            message: message.into(),
        }
    }

    /// The calibration file `path` that could not be read or written.
    pub fn calibration(path: impl Into<PathBuf>, source: CalibError) -> DataError {
        DataError::Calibration {
            path: path.into(),
            source,
        }
    }

    /// The calibration file `path`, read, holds something that does not fit the recording.
    pub fn calibration_content(path: impl Into<PathBuf>, message: impl Into<String>) -> DataError {
        DataError::CalibrationContent {
            path: path.into(),
            message: message.into(),
        }
    }

    /// The TOML text of `path` does not parse into what it should.
    pub fn toml_syntax(path: impl Into<PathBuf>, source: toml::de::Error) -> DataError {
        DataError::TomlSyntax {
            path: path.into(),
            source,
        }
    }

    /// The image file `path` could not be decoded or encoded.
    pub fn image(path: impl Into<PathBuf>, source: image::ImageError) -> DataError {
        DataError::Image {
            path: path.into(),
            source,
        }
    }
}

impl From<draw::PngError> for DataError {
    fn from(error: draw::PngError) -> DataError {
        match error {
            draw::PngError::Encode { path, source } => DataError::Image { path, source },
            draw::PngError::Write(error) => DataError::Write(error),
        }
    }
}
