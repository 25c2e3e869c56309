//! The in-memory dataset every layout is read into: cameras, sessions of synchronized frames
//! (image folders or videos, decoded on demand), optional ground truth, split and scene.
//! Nothing downstream knows which layout or frame source a session came from.

use crate::error::DataError;
use crate::frame_source::FrameSource;
use crate::options::Layout;
use crate::project::Split;
use geometry::Rig;
use image::RgbImage;
use pose::PoseSequence;
use rayon::prelude::*;
use std::path::PathBuf;

/// What the model needs to know about the recorded volume (`config.toml` `[bkind3d]`, or
/// derived from the recording when a layout has no such section).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub units: String,
    pub fps: f64,
    pub cube_centre: [f64; 3],
    pub cube_side: f64,
    /// Suggested gap between the two frames of a training pair, frames.
    pub frame_gap: usize,
}

/// One recording session: synchronized frames of every camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    pub name: String,
    pub frame_count: usize,
    /// Ground truth; its `frames` are session frame indices (what [`Session::load_frame`]
    /// takes).
    pub ground_truth: Option<PoseSequence>,
    /// This session's cameras, sized like the frames [`Session::load_frame`] returns (layouts
    /// with one calibration per recording day, such as Rat7M, differ between sessions).
    pub rig: Rig,
    pub(crate) source: FrameSource,
}

impl Session {
    /// Frame `t` of view `view` (rig order).
    pub fn load_frame(&self, view: usize, t: usize) -> Result<RgbImage, DataError> {
        let out_of_range = || DataError::FrameOutOfRange {
            session: self.name.clone(),
            view,
            frame: t,
            frame_count: self.frame_count,
            views: self.view_count(),
        };
        if t >= self.frame_count {
            return Err(out_of_range());
        }
        self.source.load(view, t).ok_or_else(out_of_range)?
    }

    /// Frame `t` of every view, in rig order (views decoded in parallel).
    pub fn load_frame_set(&self, t: usize) -> Result<Vec<RgbImage>, DataError> {
        self.load_views(&(0..self.view_count()).collect::<Vec<_>>(), t)
    }

    /// Frame `t` of the views `views` (rig indices), in that order, decoded in parallel.
    pub fn load_views(&self, views: &[usize], t: usize) -> Result<Vec<RgbImage>, DataError> {
        views
            .par_iter()
            .map(|&view| self.load_frame(view, t))
            .collect()
    }

    /// Number of views.
    pub fn view_count(&self) -> usize {
        self.source.view_count()
    }

    /// True when the frames are decoded from video files.
    pub fn is_video(&self) -> bool {
        matches!(self.source, FrameSource::Video(_))
    }
}

/// A whole dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub root: PathBuf,
    /// The layout it was read as (never `Auto`).
    pub layout: Layout,
    /// Cameras, sized like the frames: the first session's (see [`Session::rig`]).
    pub rig: Rig,
    pub sessions: Vec<Session>,
    pub split: Option<Split>,
    pub scene: Scene,
    /// Problems that did not stop reading (such as views of different lengths cut to their
    /// common range), one sentence each, naming the files.
    pub warnings: Vec<String>,
}

impl Dataset {
    /// The session called `name`.
    pub fn session(&self, name: &str) -> Option<&Session> {
        self.sessions.iter().find(|s| s.name == name)
    }

    /// Sessions of the train split (all sessions when there is no split).
    pub fn train_sessions(&self) -> Vec<&Session> {
        match &self.split {
            Some(split) => split.train.iter().filter_map(|n| self.session(n)).collect(),
            None => self.sessions.iter().collect(),
        }
    }

    /// Sessions of the test split (none when there is no split).
    pub fn test_sessions(&self) -> Vec<&Session> {
        self.split
            .iter()
            .flat_map(|split| split.test.iter().filter_map(|n| self.session(n)))
            .collect()
    }
}
