//! `bkind3d data info`: what a dataset folder holds (layout, sessions, cameras, frame counts,
//! resolution, frame rate, ground truth) and every problem found while reading it.

use crate::dataset::{Dataset, Scene};
use crate::frame_source::FrameSource;
use crate::image_file::check_image_file;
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
    /// Every problem found: the error that stopped reading, or the problems of a read that
    /// went through, errors first. Empty when all is well.
    pub problems: Vec<String>,
    /// How many of the first `problems` are errors: what `bkind3d train` would refuse (a
    /// session that cannot be read, a damaged or wrongly sized frame, a split naming a
    /// session the dataset does not have); the others are warnings.
    pub errors: usize,
}

impl DataInfo {
    /// True when the dataset was read without any problem.
    pub fn is_clean(&self) -> bool {
        self.layout.is_some() && self.problems.is_empty()
    }

    /// The problems that are errors (what training would refuse).
    pub fn errors(&self) -> &[String] {
        &self.problems[..self.errors.min(self.problems.len())]
    }

    /// The problems that are only warnings.
    pub fn warnings(&self) -> &[String] {
        &self.problems[self.errors.min(self.problems.len())..]
    }
}

/// Reads `root` as `options` say, leaving out sessions that cannot be read, and reports on
/// it; never fails: problems (sessions left out, warnings, or the error that stopped
/// reading) are listed in the report. Beyond what opening checks, every image frame's
/// header (its size, the same for all frames) and structure (a PNG's chunks and their
/// checksums up to `IEND`, a JPEG's start and end markers) are checked, every video frame is
/// decoded on ffmpeg's fast path, and the split is checked against the sessions found.
pub fn inspect(root: &Path, options: &OpenOptions) -> DataInfo {
    inspect_with(root, options, &mut |_, _| {})
}

/// [`inspect`], telling `progress(done, total)` how many of the files whose frames are checked
/// (each video file, each image) are done, in order, ending at `(total, total)`.
pub fn inspect_with(
    root: &Path,
    options: &OpenOptions,
    progress: &mut (dyn FnMut(usize, usize) + Send),
) -> DataInfo {
    let options = OpenOptions {
        skip_bad_sessions: true,
        ..options.clone()
    };
    match Dataset::open_with(root, &options) {
        Ok(dataset) => {
            let mut info = describe(&dataset);
            let mut errors = frame_problems(&dataset, progress);
            errors.extend(split_problems(&dataset, &mut info.problems));
            let (left_out, warnings): (Vec<String>, Vec<String>) =
                info.problems.drain(..).partition(|p| stops_training(p));
            info.errors = errors.len() + left_out.len();
            info.problems = left_out.into_iter().chain(errors).chain(warnings).collect();
            info
        }
        Err(error) => DataInfo {
            root: root.to_path_buf(),
            layout: None,
            scene: None,
            split: None,
            sessions: Vec::new(),
            problems: vec![error.to_string()],
            errors: 1,
        },
    }
}

/// True for a problem of a lenient read that a strict read (training's) fails on: a
/// session left out, or a split entry dropped with it.
fn stops_training(problem: &str) -> bool {
    (problem.starts_with("session ") && problem.contains(" left out: "))
        || problem.ends_with(" left out of the split")
}

/// Replaces the warnings of split entries naming a session the dataset does not have at all
/// (not one left out because it could not be read) by errors saying so; returns them.
fn split_problems(dataset: &Dataset, problems: &mut Vec<String>) -> Vec<String> {
    let path = dataset.root.join(crate::project::SPLIT);
    let Ok(Some(split)) = crate::project::read_split(&dataset.root) else {
        return Vec::new();
    };
    let known: Vec<&str> = dataset.sessions.iter().map(|s| s.name.as_str()).collect();
    let mut errors = Vec::new();
    for (list, names) in split.lists() {
        for name in names {
            let left_out = problems
                .iter()
                .any(|p| p.starts_with(&format!("session {name} left out: ")));
            if known.contains(&name.as_str()) || left_out {
                continue;
            }
            let dropped = format!("{}: session {name} left out of the split", path.display());
            problems.retain(|p| p != &dropped);
            errors.push(format!(
                "{}: {list} names session {name}, which is not in the dataset (it has {})",
                path.display(),
                known.join(", ")
            ));
        }
    }
    errors
}

/// A `progress(done, total)` callback that rayon's threads may call in turn.
type Progress<'a> = &'a mut (dyn FnMut(usize, usize) + Send);

/// The files checked so far, told to a progress callback from rayon's threads in order.
struct Checked<'a> {
    done: std::sync::Mutex<(usize, Progress<'a>)>,
    total: usize,
}

impl<'a> Checked<'a> {
    fn new(total: usize, progress: Progress<'a>) -> Checked<'a> {
        progress(0, total);
        Checked {
            done: std::sync::Mutex::new((0, progress)),
            total,
        }
    }

    /// Counts one more file checked.
    fn one(&self) {
        let mut done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        done.0 += 1;
        let count = done.0;
        (done.1)(count, self.total);
    }
}

/// At most this many damaged frames are listed one by one; the rest are counted.
const LISTED_FRAMES: usize = 5;

/// The damaged, unreadable or wrongly sized frames of every session read: each image file's
/// header and structure ([`crate::image_file::check_image_file`]), every frame of each video decoded on
/// ffmpeg's fast path ([`video_problems`]); `progress` counts the files checked.
fn frame_problems(
    dataset: &Dataset,
    progress: &mut (dyn FnMut(usize, usize) + Send),
) -> Vec<String> {
    use rayon::prelude::*;
    let videos = video_files(dataset);
    let images: usize = dataset
        .sessions
        .iter()
        .map(|s| match &s.source {
            FrameSource::ImageFolders { files, .. } => files.iter().map(Vec::len).sum(),
            FrameSource::Video(_) => 0,
        })
        .sum();
    let checked = Checked::new(videos.len() + images, progress);
    let mut bad = video_problems(&videos, &checked);
    let mut expected: Option<([u32; 2], PathBuf)> = None;
    for session in &dataset.sessions {
        let FrameSource::ImageFolders { files, .. } = &session.source else {
            continue;
        };
        for view in files {
            let Some(first) = view.first() else { continue };
            let checked: Vec<(usize, Result<[u32; 2], String>)> = view
                .par_iter()
                .enumerate()
                .map(|(i, path)| {
                    let result = check_image_file(path);
                    checked.one();
                    (i, result)
                })
                .collect();
            for (i, result) in checked {
                let path = &view[i];
                match result {
                    Err(problem) => bad.push(format!("{}: {problem}", path.display())),
                    Ok(size) => match &expected {
                        None => expected = Some((size, first.clone())),
                        Some((want, reference)) if *want != size => bad.push(format!(
                            "{}: is {}x{}, but {} is {}x{} (every frame must have one size)",
                            path.display(),
                            size[0],
                            size[1],
                            reference.display(),
                            want[0],
                            want[1]
                        )),
                        Some(_) => {}
                    },
                }
            }
        }
    }
    if bad.len() > LISTED_FRAMES {
        let more = bad.len() - LISTED_FRAMES;
        bad.truncate(LISTED_FRAMES);
        bad.push(format!(
            "... and {more} more damaged or wrongly sized frames"
        ));
    }
    bad
}

/// Every video file of every session read.
fn video_files(dataset: &Dataset) -> Vec<&Path> {
    dataset
        .sessions
        .iter()
        .filter_map(|s| match &s.source {
            FrameSource::Video(video) => Some(video),
            FrameSource::ImageFolders { .. } => None,
        })
        .flat_map(|v| v.views.iter().flat_map(|view| view.stream.chunks()))
        .map(|chunk| chunk.path.as_path())
        .collect()
}

/// What decoding reports of each of `videos` ([`crate::video::check_decodes`]), one line per
/// damaged file, each counted in `checked`.
fn video_problems(videos: &[&Path], checked: &Checked) -> Vec<String> {
    use rayon::prelude::*;
    videos
        .par_iter()
        .filter_map(|path| {
            let decoded = crate::video::check_decodes(path);
            checked.one();
            decoded
                .err()
                .map(|problem| format!("{}: {problem}", path.display()))
        })
        .collect()
}

/// The report of an opened dataset.
pub fn describe(dataset: &Dataset) -> DataInfo {
    let relative = |p: &Path| p.strip_prefix(&dataset.root).unwrap_or(p).to_path_buf();
    let truths: Vec<_> = dataset
        .sessions
        .iter()
        .map(|s| s.truth.load_with_warning(&s.name))
        .collect();
    let sessions = dataset
        .sessions
        .iter()
        .enumerate()
        .map(|(index, session)| {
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
                ground_truth: truths[index]
                    .as_ref()
                    .ok()
                    .and_then(|(t, _)| t.as_ref())
                    .map(|t| (t.joint_names.len(), t.frames.len())),
            }
        })
        .collect();
    let mut problems: Vec<String> = dataset.warnings.iter().map(|w| plain_warning(w)).collect();
    // Ground truth is read here only to warn: locating, training and predicting never read it.
    for (session, truth) in dataset.sessions.iter().zip(&truths) {
        match truth {
            Err(error) => problems.push(format!(
                "the ground truth of session {} cannot be read (evaluation will fail; \
                 training does not read it): {error}",
                session.name
            )),
            Ok((_, warning)) => problems.extend(warning.clone()),
        }
    }
    problems.extend(crate::cube::outside_warning(dataset, &dataset.scene));
    let errors = problems.iter().filter(|p| stops_training(p)).count();
    problems.sort_by_key(|p| !stops_training(p));
    DataInfo {
        root: dataset.root.clone(),
        layout: Some(dataset.layout),
        scene: Some(dataset.scene.clone()),
        split: dataset.split.clone(),
        sessions,
        problems,
        errors,
    }
}

/// A warning of the readers said for the user (the dataset-wide rig note names an API).
fn plain_warning(warning: &str) -> String {
    match warning.strip_prefix("sessions have different calibrations; Dataset::rig is session ") {
        Some(rest) => format!(
            "sessions do not share one calibration (their cameras differ once fitted to the frame sizes; see the warnings above): each session uses its own, the dataset's is session {}",
            rest.split("'s").next().unwrap_or(rest)
        ),
        None => warning.to_string(),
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
            Some(split) => writeln!(
                f,
                "split: train {:?}, validation {:?}, test {:?}",
                split.train, split.validation, split.test
            )?,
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
            let kinds = self.errors().iter().map(|p| ("error", p));
            kinds
                .chain(self.warnings().iter().map(|p| ("warning", p)))
                .try_for_each(|(kind, p)| writeln!(f, "  - {kind}: {p}"))
        }
    }
}
