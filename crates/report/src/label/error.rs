//! Why labelled videos could not be made: every error names the session, camera or file at
//! fault.

use super::MAX_VIDEO_SIDE;
use data::DataError;
use std::path::PathBuf;

/// Why labelled videos could not be made. Each names the session, camera or file at fault.
#[derive(Debug, thiserror::Error)]
pub enum LabelError {
    /// A session asked for is not in the dataset.
    #[error(
        "no session {session:?} in the dataset {}: its sessions are {}",
        dataset.display(),
        available.join(", ")
    )]
    UnknownSession {
        /// The name asked for.
        session: String,
        /// The dataset folder.
        dataset: PathBuf,
        /// The dataset's sessions.
        available: Vec<String>,
    },
    /// A session has no keypoints in the predictions folder.
    #[error(
        "session {session:?} has no predictions in {} (no {session}.npz, no {session}.csv): \
         run `bkind3d predict` on this dataset, or choose sessions with --session",
        folder.display()
    )]
    NoPredictions {
        /// The session.
        session: String,
        /// The predictions folder.
        folder: PathBuf,
    },
    /// A camera asked for is not in a session's rig.
    #[error(
        "no camera {camera:?} in session {session:?}: its cameras are {}",
        available.join(", ")
    )]
    UnknownCamera {
        /// The name asked for.
        camera: String,
        /// The session.
        session: String,
        /// The session's cameras.
        available: Vec<String>,
    },
    /// The recording has fewer frames than the predictions.
    #[error(
        "session {session:?}: the predictions in {} run to frame {last}, but {what} holds \
         only {frames} frames (frames 0 to {}): were they predicted from another recording?",
        file.display(),
        frames.saturating_sub(1)
    )]
    VideoTooShort {
        /// The session.
        session: String,
        /// The predictions file.
        file: PathBuf,
        /// The last predicted frame.
        last: usize,
        /// Frames the recording holds.
        frames: usize,
        /// Which recording: a camera's video, or the session.
        what: String,
    },
    /// A frame could not be read.
    #[error("session {session:?}, camera {camera}, frame {frame}: {source}")]
    Frame {
        /// The session.
        session: String,
        /// The camera.
        camera: String,
        /// The frame.
        frame: usize,
        /// What decoding said.
        #[source]
        source: Box<DataError>,
    },
    /// A frame of another size than its camera's calibration.
    #[error(
        "session {session:?}, camera {camera}, frame {frame}: the frame is {}x{} pixels, the \
         calibration {}x{}",
        size[0], size[1], calibration[0], calibration[1]
    )]
    FrameSize {
        /// The session.
        session: String,
        /// The camera.
        camera: String,
        /// The frame.
        frame: usize,
        /// The frame's size, pixels.
        size: [u32; 2],
        /// The calibration's.
        calibration: [u32; 2],
    },
    /// A predictions file with another number of confidences than keypoint positions.
    #[error("{}: {confidences} confidences for {positions} keypoint positions", file.display())]
    ConfidenceCount {
        /// The predictions file.
        file: PathBuf,
        /// Confidences it holds.
        confidences: usize,
        /// Keypoint positions it holds.
        positions: usize,
    },
    /// A camera with the name of the 3D video, which would overwrite it.
    #[error(
        "session {session:?} has a camera named {:?}, the name of the 3D video: label it \
         without --skeleton-3d, or into another folder",
        super::SKELETON_3D
    )]
    CameraNamedLike3d {
        /// The session.
        session: String,
    },
    /// No session was asked for.
    #[error("no session to label")]
    NoSession,
    /// A thread drawing a session's videos panicked.
    #[error("session {session:?}: a labelling thread panicked")]
    Panicked {
        /// The session.
        session: String,
    },
    /// Stopped by the caller (Ctrl-C); the unfinished videos were removed.
    #[error("interrupted")]
    Interrupted,
    /// `ffmpeg`, which encodes the videos, cannot be run (checked before anything is written).
    #[error("labelled videos are encoded by ffmpeg, which cannot be run here: install it (e.g. `apt-get install ffmpeg`); nothing was written to {}", out.display())]
    NoEncoder {
        /// The output folder.
        out: PathBuf,
    },
    /// A video would be larger than an encoder takes.
    #[error("session {session:?}, camera {camera}: the labelled video would be {}x{} pixels, over the {MAX_VIDEO_SIDE}-pixel side an H.264 encoder takes (lower --min-width)", size[0], size[1])]
    TooLarge {
        /// The session.
        session: String,
        /// The camera.
        camera: String,
        /// The size asked for, `[width, height]` (saturated at `u32::MAX`).
        size: [u32; 2],
    },
    /// The output folder is not one `label` may write into.
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// A video could not be encoded, or the dataset could not be read.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A predictions file could not be read.
    #[error(transparent)]
    Format(#[from] pose::FormatError),
    /// The run folder could not be read.
    #[error(transparent)]
    Run(#[from] run::RunConfigError),
    /// An output folder could not be made.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}
