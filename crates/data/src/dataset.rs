//! Reading a dataset laid out like an Anipose project (what `bkind3d synth` writes, and real
//! recordings arranged the same way): calibration, config, sessions of per-camera frames,
//! optional ground truth and split.

use crate::error::DataError;
use crate::ground_truth::{read_csv, GroundTruth};
use crate::layout::{self, Split};
use geometry::rig::natural_cmp;
use geometry::Rig;
use image::RgbImage;
use std::path::{Path, PathBuf};

/// What the model needs to know about the recorded volume (`config.toml` `[bkind3d]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub units: String,
    pub fps: f64,
    pub cube_centre: [f64; 3],
    pub cube_side: f64,
    /// Suggested gap between the two frames of a training pair, frames.
    pub frame_gap: usize,
}

/// Where a session's frames come from.
#[derive(Clone, Debug, PartialEq)]
enum FrameSource {
    /// One folder of PNG images per view; `files[view][t]`.
    PngFolders { files: Vec<Vec<PathBuf>> },
}

/// One recording session: synchronized frames of every camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    pub name: String,
    pub frame_count: usize,
    pub ground_truth: Option<GroundTruth>,
    source: FrameSource,
}

impl Session {
    /// Frame `t` of view `view` (rig order).
    pub fn load_frame(&self, view: usize, t: usize) -> Result<RgbImage, DataError> {
        match &self.source {
            FrameSource::PngFolders { files } => {
                let path = files.get(view).and_then(|v| v.get(t)).ok_or_else(|| {
                    DataError::FrameOutOfRange {
                        session: self.name.clone(),
                        view,
                        frame: t,
                        frame_count: self.frame_count,
                        views: files.len(),
                    }
                })?;
                let image = image::open(path).map_err(|e| DataError::Image {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                Ok(image.into_rgb8())
            }
        }
    }

    /// Frame `t` of every view, in rig order.
    pub fn load_frame_set(&self, t: usize) -> Result<Vec<RgbImage>, DataError> {
        (0..self.view_count())
            .map(|view| self.load_frame(view, t))
            .collect()
    }

    /// Number of views.
    pub fn view_count(&self) -> usize {
        match &self.source {
            FrameSource::PngFolders { files } => files.len(),
        }
    }
}

/// A whole dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub root: PathBuf,
    /// Cameras, sized like the frames.
    pub rig: Rig,
    pub sessions: Vec<Session>,
    pub split: Option<Split>,
    pub scene: Scene,
}

impl Dataset {
    /// Opens and validates the dataset at `root`.
    pub fn open(root: &Path) -> Result<Dataset, DataError> {
        if !root.is_dir() {
            return Err(DataError::layout(root, "is not a dataset folder"));
        }
        let section = layout::read_scene_section(root)?;
        let calibration = root.join(layout::CALIBRATION);
        let rig =
            geometry::calib::anipose::read(&calibration).map_err(|e| DataError::Calibration {
                path: calibration.clone(),
                message: e.to_string(),
            })?;
        if rig.len() < 2 {
            return Err(DataError::Calibration {
                path: calibration,
                message: format!("needs at least 2 cameras, has {}", rig.len()),
            });
        }
        let frames_root = root.join(layout::FRAMES);
        if !frames_root.is_dir() {
            return Err(DataError::layout(&frames_root, "missing: frames/<session>/<camera>/*.png is the supported frame source (video input comes later)"));
        }
        let mut sessions = Vec::new();
        for name in sorted_entries(&frames_root, |p| p.is_dir())? {
            sessions.push(open_session(root, &name, &rig)?);
        }
        if sessions.is_empty() {
            return Err(DataError::layout(&frames_root, "has no session folders"));
        }
        let rig = sized_like_frames(&rig, &sessions, &calibration)?;
        let split = layout::read_split(root)?;
        if let Some(split) = &split {
            for name in split.train.iter().chain(&split.test) {
                if !sessions.iter().any(|s| &s.name == name) {
                    return Err(DataError::layout(
                        root.join(layout::SPLIT),
                        format!("names session {name}, which has no frames"),
                    ));
                }
            }
        }
        let scene = Scene {
            units: section.units,
            fps: section.fps,
            cube_centre: section.cube_centre,
            cube_side: section.cube_side,
            frame_gap: section.frame_gap_frames,
        };
        Ok(Dataset {
            root: root.to_path_buf(),
            rig,
            sessions,
            split,
            scene,
        })
    }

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

/// Names of the entries of `dir` that satisfy `keep`, in natural order.
fn sorted_entries(dir: &Path, keep: impl Fn(&Path) -> bool) -> Result<Vec<String>, DataError> {
    let entries = std::fs::read_dir(dir).map_err(|e| DataError::io(dir, e))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| DataError::io(dir, e))?;
        if keep(&entry.path()) {
            names.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    names.sort_by(|a, b| natural_cmp(a, b));
    Ok(names)
}

fn open_session(root: &Path, name: &str, rig: &Rig) -> Result<Session, DataError> {
    let mut files = Vec::with_capacity(rig.len());
    for camera in rig.names() {
        let dir = layout::frame_dir(root, name, camera);
        if !dir.is_dir() {
            return Err(DataError::layout(
                &dir,
                format!("session {name} has no frames for camera {camera}"),
            ));
        }
        let is_png =
            |p: &Path| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let view: Vec<PathBuf> = sorted_entries(&dir, is_png)?
            .into_iter()
            .map(|f| dir.join(f))
            .collect();
        if view.is_empty() {
            return Err(DataError::layout(
                &dir,
                format!("session {name}, camera {camera}: no PNG frames"),
            ));
        }
        if let Some(first) = files.first().map(Vec::len) {
            if view.len() != first {
                return Err(DataError::layout(
                    &dir,
                    format!(
                        "session {name}: camera {camera} has {} frames, camera {} has {first}",
                        view.len(),
                        rig.names()[0]
                    ),
                ));
            }
        }
        files.push(view);
    }
    let frame_count = files[0].len();
    let truth_path = layout::ground_truth_path(root, name);
    let ground_truth = if truth_path.is_file() {
        Some(read_csv(&truth_path)?)
    } else {
        None
    };
    if let Some(truth) = &ground_truth {
        if let Some(&last) = truth.frames.iter().max() {
            if last >= frame_count {
                return Err(DataError::layout(
                    &truth_path,
                    format!("has frame {last}, session {name} has {frame_count} frames"),
                ));
            }
        }
    }
    Ok(Session {
        name: name.to_string(),
        frame_count,
        ground_truth,
        source: FrameSource::PngFolders { files },
    })
}

/// Checks that all views have frames of one size (first and last frame of each view) and
/// returns the rig resized to it when the calibration was made at another resolution.
fn sized_like_frames(
    rig: &Rig,
    sessions: &[Session],
    calibration: &Path,
) -> Result<Rig, DataError> {
    let mut size: Option<([u32; 2], PathBuf)> = None;
    for session in sessions {
        let FrameSource::PngFolders { files } = &session.source;
        for view in files {
            for path in [&view[0], &view[view.len() - 1]] {
                let (w, h) = image::image_dimensions(path).map_err(|e| DataError::Image {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                match &size {
                    None => size = Some(([w, h], path.clone())),
                    Some((s, first)) if *s != [w, h] => {
                        return Err(DataError::layout(
                            path,
                            format!("is {w}x{h}, but {} is {}x{}", first.display(), s[0], s[1]),
                        ));
                    }
                    _ => {}
                }
            }
        }
    }
    let Some(([w, h], _)) = size else {
        return Ok(rig.clone());
    };
    if rig.cameras().iter().all(|c| c.size == [w, h]) {
        return Ok(rig.clone());
    }
    for camera in rig.cameras() {
        let [cw, ch] = camera.size;
        let aspect_gap = (cw as f64 / ch as f64 - w as f64 / h as f64).abs();
        if aspect_gap > 0.01 * (w as f64 / h as f64) {
            return Err(DataError::Calibration {
                path: calibration.to_path_buf(),
                message: format!("camera {} is calibrated at {cw}x{ch}, frames are {w}x{h} (another aspect ratio)", camera.name),
            });
        }
    }
    Ok(rig.resized(w, h))
}
