//! The in-memory dataset every layout is read into: cameras, sessions of synchronized frames
//! (image folders or videos, decoded on demand), optional ground truth, split and scene.
//! Nothing downstream knows which layout or frame source a session came from.

use crate::error::DataError;
use crate::frame_source::FrameSource;
use crate::options::Layout;
use crate::project::Split;
use crate::truth::GroundTruth;
use geometry::units::LengthUnit;
use geometry::Rig;
use image::RgbImage;
use pose::PoseSequence;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What the model needs to know about the recorded volume (`config.toml` `[bkind3d]`, or
/// derived from the recording when a layout has no such section).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scene {
    /// Unit of every world length (calibration, cube, ground truth); `None` when the dataset
    /// does not say (an anipose project without `[bkind3d] units`: the calibration's unit).
    pub units: Option<LengthUnit>,
    /// Frames per second of every view.
    pub fps: f64,
    /// Centre of the reconstruction cube, world units.
    pub cube_centre: [f64; 3],
    /// Side of the reconstruction cube, world units.
    pub cube_side: f64,
    /// Suggested gap between the two frames of a training pair, seconds of the recording.
    pub frame_gap_s: f64,
    /// Side of a cube centred on the subject that holds its whole body, world units (the
    /// user's `--subject-side`, else the median of the localiser tracks' suggested sides);
    /// `None` without tracks. Subject-centred volumes use it.
    #[serde(default)]
    pub subject_side: Option<f64>,
}

impl Scene {
    /// The suggested frame gap in frames of the recording's clock (at least 1).
    pub fn frame_gap_frames(&self) -> usize {
        ((self.frame_gap_s * self.fps).round() as usize).max(1)
    }
}

/// One recording session: synchronized frames of every camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    /// The session's name, unique in its dataset (`s01-d1`, `day1/walk`, `S9/Walking-1`).
    pub name: String,
    /// Frames of every view (frame sets `0..frame_count`).
    pub frame_count: usize,
    /// Where the ground truth is (read only by [`Session::ground_truth`]); its `frames` are
    /// session frame indices (what [`Session::load_frame`] takes).
    pub truth: GroundTruth,
    /// This session's cameras, sized like the frames [`Session::load_frame`] returns (layouts
    /// with one calibration per recording day, such as Rat7M, differ between sessions).
    pub rig: Rig,
    /// The subject's centre per frame found by the label-free localiser (`bkind3d locate`),
    /// when the dataset has a track of this session.
    pub track: Option<crate::track::SubjectTrack>,
    /// The calibration file [`Session::rig`] was read from.
    pub(crate) calibration: PathBuf,
    pub(crate) source: FrameSource,
}

impl Session {
    /// The session's ground truth, read now: only evaluation, reports and the warnings of
    /// `data info` ask for it. An error names the file and its problem.
    pub fn ground_truth(&self) -> Result<Option<PoseSequence>, DataError> {
        self.truth.load(&self.name)
    }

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

    /// The frame `offset` frames of the recording's own clock after session frame `t` in view
    /// `view` (`offset` 0 is frame `t`): a training pair's second frame, which the session's
    /// subsampling need not have kept.
    pub fn load_frame_after(
        &self,
        view: usize,
        t: usize,
        offset: usize,
    ) -> Result<RgbImage, DataError> {
        if t >= self.frame_count {
            return Err(self.out_of_range(view, t));
        }
        self.source
            .load_after(view, t, offset)
            .ok_or_else(|| self.out_of_range(view, t + offset))?
    }

    /// True when every view recorded the frame `offset` clock frames after session frame `t`.
    pub fn has_frame_after(&self, t: usize, offset: usize) -> bool {
        t < self.frame_count && self.source.has_after(t, offset)
    }

    /// Every file the session's frames are decoded from (image files or video chunks), to
    /// tell when a copy of its frames is stale.
    pub fn source_files(&self) -> Vec<PathBuf> {
        self.source.files()
    }

    fn out_of_range(&self, view: usize, frame: usize) -> DataError {
        DataError::FrameOutOfRange {
            session: self.name.clone(),
            view,
            frame,
            frame_count: self.frame_count,
            views: self.view_count(),
        }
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

    /// The calibration file the session's cameras were read from.
    pub fn calibration(&self) -> &Path {
        &self.calibration
    }
}

/// A whole dataset: every session of one folder, read by one layout reader
/// ([`Dataset::open`]), with its split and scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// The folder it was read from.
    pub root: PathBuf,
    /// The layout it was read as (never `Auto`).
    pub layout: Layout,
    /// Cameras, sized like the frames: the first session's (see [`Session::rig`]).
    pub rig: Rig,
    /// The sessions, in the layout's order (natural order of their names or files).
    pub sessions: Vec<Session>,
    /// Train and test sessions by name (every name is one of [`Dataset::sessions`]); `None`
    /// when the dataset has no split (all sessions train). Select with
    /// [`Dataset::train_indices`] / [`Dataset::test_indices`].
    pub split: Option<Split>,
    /// The recorded volume and frame rate.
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

    /// Indices into [`Dataset::sessions`] of the train split, in dataset order: every
    /// session when there is no split. The one train-session selection of the project.
    pub fn train_indices(&self) -> Vec<usize> {
        self.indices(|split, name| split.is_train(name), true)
    }

    /// Indices into [`Dataset::sessions`] of the test split, in dataset order: none when
    /// there is no split.
    pub fn test_indices(&self) -> Vec<usize> {
        self.indices(|split, name| split.is_test(name), false)
    }

    /// Sessions of the train split, in dataset order ([`Dataset::train_indices`]).
    pub fn train_sessions(&self) -> Vec<&Session> {
        self.train_indices()
            .into_iter()
            .map(|i| &self.sessions[i])
            .collect()
    }

    /// Sessions of the test split, in dataset order ([`Dataset::test_indices`]).
    pub fn test_sessions(&self) -> Vec<&Session> {
        self.test_indices()
            .into_iter()
            .map(|i| &self.sessions[i])
            .collect()
    }

    /// Names of the sessions at `indices` (from [`Dataset::train_indices`], ...).
    pub fn session_names(&self, indices: &[usize]) -> Vec<&str> {
        indices
            .iter()
            .map(|&i| self.sessions[i].name.as_str())
            .collect()
    }

    /// Indices of the sessions `chosen` keeps; `without_split` says whether all are kept when
    /// there is no split.
    fn indices(&self, chosen: impl Fn(&Split, &str) -> bool, without_split: bool) -> Vec<usize> {
        (0..self.sessions.len())
            .filter(|&i| match &self.split {
                Some(split) => chosen(split, &self.sessions[i].name),
                None => without_split,
            })
            .collect()
    }
}
