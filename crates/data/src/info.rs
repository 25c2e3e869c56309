//! `bkind3d data info`: what a dataset folder holds (layout, sessions, cameras, frame counts,
//! resolution, frame rate, ground truth) and every problem found while reading it.

use crate::dataset::{Dataset, Scene};
use crate::frame_source::FrameSource;
use crate::options::Layout;
use crate::options::OpenOptions;
use crate::project::Split;
use std::fmt;
use std::path::{Path, PathBuf};

/// One camera of one session as recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfo {
    /// The camera's name.
    pub name: String,
    /// Size `[width, height]` of the frames delivered.
    pub size: [u32; 2],
    /// Frames per second of its video (`None` for image folders).
    pub fps: Option<f64>,
    /// Frames on disk (before cutting to the session's common range).
    pub recorded_frames: usize,
    /// Codec of its video, or the image file extension (`png`, `jpg`) for image folders.
    pub codec: String,
    /// The video files or the first image, relative to the dataset root where possible.
    pub files: Vec<PathBuf>,
}

/// One session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionInfo {
    /// The session's name.
    pub name: String,
    /// Frame sets of the session (after cutting views to their common range).
    pub frame_count: usize,
    /// Its cameras, in rig order.
    pub cameras: Vec<CameraInfo>,
    /// `(joints, frames)` of the ground truth, `None` without.
    pub ground_truth: Option<(usize, usize)>,
}

/// The report of [`inspect`].
#[derive(Clone, Debug, PartialEq)]
pub struct DataInfo {
    /// The folder inspected.
    pub root: PathBuf,
    /// The layout read (`None` when the folder could not be read at all).
    pub layout: Option<Layout>,
    /// The scene read or derived (`None` when the folder could not be read).
    pub scene: Option<Scene>,
    /// The train / test split, if the dataset has one.
    pub split: Option<Split>,
    /// The sessions read.
    pub sessions: Vec<SessionInfo>,
    /// Every problem found: the error that stopped reading, or the warnings of a read that
    /// went through. Empty when all is well.
    pub problems: Vec<String>,
}

impl DataInfo {
    /// True when the dataset was read without any problem.
    pub fn is_clean(&self) -> bool {
        self.layout.is_some() && self.problems.is_empty()
    }
}

/// Reads `root` as `options` say, leaving out sessions that cannot be read, and reports on
/// it; never fails: problems (sessions left out, warnings, or the error that stopped
/// reading) are listed in the report.
pub fn inspect(root: &Path, options: &OpenOptions) -> DataInfo {
    let options = OpenOptions {
        skip_bad_sessions: true,
        ..options.clone()
    };
    match Dataset::open_with(root, &options) {
        Ok(dataset) => describe(&dataset),
        Err(error) => DataInfo {
            root: root.to_path_buf(),
            layout: None,
            scene: None,
            split: None,
            sessions: Vec::new(),
            problems: vec![error.to_string()],
        },
    }
}

/// The report of an opened dataset.
pub fn describe(dataset: &Dataset) -> DataInfo {
    let relative = |p: &Path| p.strip_prefix(&dataset.root).unwrap_or(p).to_path_buf();
    let sessions = dataset
        .sessions
        .iter()
        .map(|session| {
            let cameras = session
                .rig
                .cameras()
                .iter()
                .enumerate()
                .map(|(view, camera)| {
                    let (fps, recorded_frames, codec, files) = match &session.source {
                        FrameSource::ImageFolders { files, .. } => {
                            let view_files = &files[view];
                            (
                                None,
                                view_files.len(),
                                view_files
                                    .first()
                                    .and_then(|p| p.extension())
                                    .map_or("images".into(), |e| {
                                        e.to_string_lossy().to_lowercase()
                                    }),
                                view_files.iter().take(1).map(|p| relative(p)).collect(),
                            )
                        }
                        FrameSource::Video(video) => {
                            let stream = &video.views[view].stream;
                            let files = stream.chunks().iter().map(|c| relative(&c.path)).collect();
                            (
                                Some(stream.fps()),
                                stream.frame_count(),
                                stream.chunks()[0].codec.clone(),
                                files,
                            )
                        }
                    };
                    CameraInfo {
                        name: camera.name.clone(),
                        size: camera.size,
                        fps,
                        recorded_frames,
                        codec,
                        files,
                    }
                })
                .collect();
            SessionInfo {
                name: session.name.clone(),
                frame_count: session.frame_count,
                cameras,
                ground_truth: session
                    .ground_truth
                    .as_ref()
                    .map(|t| (t.joint_names.len(), t.frames.len())),
            }
        })
        .collect();
    let mut problems = dataset.warnings.clone();
    problems.extend(crate::cube::outside_warning(dataset, &dataset.scene));
    DataInfo {
        root: dataset.root.clone(),
        layout: Some(dataset.layout),
        scene: Some(dataset.scene.clone()),
        split: dataset.split.clone(),
        sessions,
        problems,
    }
}

impl fmt::Display for DataInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let layout = self
            .layout
            .map_or("unreadable".to_string(), |l| l.to_string());
        writeln!(f, "{}: {layout}", self.root.display())?;
        if let Some(s) = &self.scene {
            writeln!(
                f,
                "scene: {} fps, units {}, cube centre [{:.1}, {:.1}, {:.1}] side {:.1}, frame gap {:.3} s ({} frames)",
                s.fps,
                s.units.map_or("calibration units".to_string(), |u| u.to_string()),
                s.cube_centre[0],
                s.cube_centre[1],
                s.cube_centre[2],
                s.cube_side,
                s.frame_gap_s,
                s.frame_gap_frames()
            )?;
        }
        match &self.split {
            Some(split) => writeln!(f, "split: train {:?}, test {:?}", split.train, split.test)?,
            None if self.layout.is_some() => writeln!(f, "split: none (all sessions train)")?,
            None => {}
        }
        if self.layout.is_some() {
            writeln!(f, "{} sessions", self.sessions.len())?;
        }
        for session in &self.sessions {
            let truth = match session.ground_truth {
                Some((joints, frames)) => {
                    format!("ground truth: {joints} joints x {frames} frames")
                }
                None => "no ground truth".to_string(),
            };
            writeln!(
                f,
                "  {}: {} frames, {} cameras, {truth}",
                session.name,
                session.frame_count,
                session.cameras.len()
            )?;
            for c in &session.cameras {
                let fps = c.fps.map_or(String::new(), |r| format!(", {r} fps"));
                let files: Vec<String> = c.files.iter().map(|p| p.display().to_string()).collect();
                writeln!(
                    f,
                    "    {}: {}x{}{fps}, {} frames recorded, {}: {}",
                    c.name,
                    c.size[0],
                    c.size[1],
                    c.recorded_frames,
                    c.codec,
                    files.join(" + ")
                )?;
            }
        }
        if self.problems.is_empty() {
            writeln!(f, "problems: none")
        } else {
            writeln!(f, "problems ({}):", self.problems.len())?;
            self.problems
                .iter()
                .try_for_each(|p| writeln!(f, "  - {p}"))
        }
    }
}
