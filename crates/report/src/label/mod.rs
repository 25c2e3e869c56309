//! Labelled videos, as anipose's `label-2d` / `label-3d` make them: per session and camera an
//! mp4 of the recording with the predicted keypoints projected into it (each camera's own
//! calibration, lens distortion included) and the learned skeleton drawn over them (line width
//! by edge weight), a fixed colour per keypoint ([`marks::keypoint_colour`], the report's
//! colours), keypoints faded where their confidence is low ([`marks::opacity`]); optionally one
//! mp4 per session of the 3D skeleton turning ([`turn::Turntable`]).
//!
//! ```text
//! OUT/<session>/<camera>.mp4        every frame of the session, full resolution
//! OUT/<session>/skeleton-3d.mp4     the 3D keypoints and skeleton, the view turning
//! ```
//!
//! Frames are streamed: each camera's video is decoded, drawn and piped to its encoder
//! (`data::video::VideoWriter`, H.264 4:2:0, odd sizes padded white, playable in browsers)
//! one frame at a time, the cameras in parallel threads, so memory does not grow with the
//! video's length. Each video is written to a temporary beside it and renamed into place
//! when complete: an error or an interrupt leaves no partial video, and videos of other
//! sessions already in `OUT` are kept.
//!
//! Everything is checked before the first frame, and before anything is written: every
//! session asked for exists and has predictions, every camera exists, no video is shorter than
//! its predictions or larger than an encoder takes, ffmpeg runs, the videos fit on the disk
//! ([`disk_need`]), and the output folder is one `label` made (its marker) or a new or empty
//! one; it stays locked while the videos are written, so that two `label`s into one folder
//! take turns.

mod error;
mod frame;
pub mod marks;
mod of_run;
mod plan;
pub mod turn;
mod video;

pub use error::LabelError;
pub use frame::label_frame;
pub use of_run::{label_run, LabelRun, LabelSummary};
pub use video::{disk_need, write_labelled_videos};

use std::path::PathBuf;

/// File stem of a session's 3D video (beside its cameras' videos).
pub const SKELETON_3D: &str = "skeleton-3d";
/// Default output folder inside a run folder.
pub const DEFAULT_FOLDER: &str = "videos-labeled";
/// The command whose marker a labelled-videos folder carries.
pub const LABEL: &str = "label";
/// The largest side of a labelled video, pixels (4K; H.264 level 5.2 and every browser play it).
pub const MAX_VIDEO_SIDE: u32 = 4096;

/// How the labels look.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelStyle {
    /// Frames narrower than this are enlarged by an integer factor (nearest neighbour) to at
    /// least this width, so that labels on small frames stay legible; wider ones are written
    /// at their own size. 0: never enlarge.
    pub min_width: u32,
    /// The confidence drawn fully opaque; `None`: each keypoint's median confidence over the
    /// session. Below it keypoints fade, down to [`LabelStyle::faded`] at half of it.
    pub confident: Option<f64>,
    /// Opacity of the least confident keypoints, in [0, 1].
    pub faded: f64,
    /// Seconds of video per full turn of the 3D view.
    pub turn_seconds: f64,
    /// Side of the 3D video, pixels.
    pub size_3d: u32,
}

impl Default for LabelStyle {
    fn default() -> Self {
        LabelStyle {
            min_width: 256,
            confident: None,
            faded: 0.25,
            turn_seconds: 8.0,
            size_3d: 512,
        }
    }
}

/// What to label and where.
#[derive(Clone, Debug)]
pub struct LabelOptions {
    /// The predictions folder (`<session>.npz`, else `<session>.csv` with `skeleton.toml`).
    pub predictions: PathBuf,
    /// The output folder.
    pub out: PathBuf,
    /// Sessions to label (default: every session of the dataset).
    pub sessions: Option<Vec<String>>,
    /// Cameras to label, by name (default: every camera of each session).
    pub cameras: Option<Vec<String>>,
    /// Also write each session's 3D skeleton turning.
    pub skeleton_3d: bool,
    /// How the labels look.
    pub style: LabelStyle,
    /// Label only this shard's sessions (the I-th of every N, in the order they are asked
    /// for), as one task of an array job; the others label the rest into the same folder.
    pub shard: Option<run::Shard>,
}

/// One video written.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledVideo {
    /// The session.
    pub session: String,
    /// The camera; `None` for the 3D video.
    pub camera: Option<String>,
    /// The file.
    pub path: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Frame size `[width, height]` (before any padding of odd sides).
    pub size: [u32; 2],
}
