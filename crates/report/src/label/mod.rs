//! Labelled videos, as anipose's `label-2d` / `label-3d` make them: per session and camera an
//! mp4 of the recording with the predicted keypoints projected into it (each camera's own
//! calibration, lens distortion included) and the learned skeleton drawn over them (line width
//! by edge weight), a fixed colour per keypoint ([`draw::keypoint_colour`], the report's
//! colours), keypoints faded where their confidence is low ([`draw::opacity`]); optionally one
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
//! its predictions or larger than an encoder takes, ffmpeg runs, and the output folder is one
//! `label` made (its marker) or a new or empty one; it stays locked while the videos are
//! written, so that two `label`s into one folder take turns.

pub mod draw;
pub mod turn;

use crate::page::overlay::{enlarge, EDGE_COLOUR};
use data::video::{OddSize, VideoWriter};
use data::{DataError, Dataset, OpenOptions, Session};
use draw::{draw_labels, keypoint_colour, opacity, Mark};
use geometry::nalgebra::Point3;
use geometry::pixel::rescale_pixel;
use geometry::Camera;
use image::RgbImage;
use predictions::{Manifest, SessionKeypoints};
use run::{RunConfig, RunPaths};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// File stem of a session's 3D video (beside its cameras' videos).
pub const SKELETON_3D: &str = "skeleton-3d";
/// Default output folder inside a run folder.
pub const DEFAULT_FOLDER: &str = "videos-labeled";
/// The command whose marker a labelled-videos folder carries.
pub const LABEL: &str = "label";
/// The largest side of a labelled video, pixels (4K; H.264 level 5.2 and every browser play it).
pub const MAX_VIDEO_SIDE: u32 = 4096;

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
    /// Predictions that do not fit together (lengths, names).
    #[error("{0}")]
    Input(String),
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

/// One session, checked and ready to draw.
struct Plan<'a> {
    session: &'a Session,
    keypoints: SessionKeypoints,
    /// Rig indices of the cameras to label.
    views: Vec<usize>,
    /// `rows[t]`: the keypoints' row of session frame `t`.
    rows: Vec<Option<usize>>,
    /// `[T * J]` opacity of every keypoint.
    opacities: Vec<f64>,
}

/// The integer enlargement that brings `width` to at least `min_width`.
fn enlargement(width: u32, min_width: u32) -> u32 {
    min_width.div_ceil(width.max(1)).max(1)
}

/// Checks that every camera's video, enlarged to `min_width`, fits an encoder.
fn check_sizes(plan: &Plan, min_width: u32) -> Result<(), LabelError> {
    for &view in &plan.views {
        let camera = &plan.session.rig.cameras()[view];
        let factor = enlargement(camera.size[0], min_width);
        let size = camera.size.map(|s| s.saturating_mul(factor));
        if size.iter().any(|&s| s > MAX_VIDEO_SIDE) {
            return Err(LabelError::TooLarge {
                session: plan.session.name.clone(),
                camera: camera.name.clone(),
                size,
            });
        }
    }
    Ok(())
}

/// Disc radius for a picture whose shorter side is `side` pixels.
fn radius_for(side: u32) -> f64 {
    (side as f64 / 100.0).max(3.0)
}

/// The median of the finite values, `None` when there is none.
fn median(mut values: Vec<f64>) -> Option<f64> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some(values[values.len() / 2])
}

/// The opacity of every keypoint of every row.
fn opacities(keypoints: &SessionKeypoints, style: &LabelStyle) -> Vec<f64> {
    let j = keypoints.poses.num_joints();
    let Some(confidence) = &keypoints.confidence else {
        return vec![1.0; keypoints.poses.positions.len()];
    };
    let references: Vec<f64> = (0..j)
        .map(|k| {
            style.confident.unwrap_or_else(|| {
                median(confidence.iter().skip(k).step_by(j).copied().collect()).unwrap_or(f64::NAN)
            })
        })
        .collect();
    confidence
        .iter()
        .enumerate()
        .map(|(i, &c)| opacity(c, references[i % j], style.faded))
        .collect()
}

/// Which of the session's videos is shortest, for the error message: `camera X's video
/// (file, N frames)` when each camera has one video file, else `the session`.
fn shortest_recording(session: &Session) -> String {
    let files = session.source_files();
    if session.is_video() && files.len() == session.view_count() {
        let shortest = files
            .iter()
            .zip(session.rig.cameras())
            .filter_map(|(f, c)| Some((data::video::probe(f).ok()?.frame_count(), c, f)))
            .min_by_key(|(n, _, _)| *n);
        if let Some((n, camera, file)) = shortest {
            return format!(
                "camera {}'s video {} ({n} frames; the session keeps the range all cameras share)",
                camera.name,
                file.display()
            );
        }
    }
    format!("session {:?}", session.name)
}

/// Checks one session and its predictions against what is asked.
fn plan<'a>(
    dataset: &'a Dataset,
    name: &str,
    options: &LabelOptions,
) -> Result<Plan<'a>, LabelError> {
    let session = dataset
        .session(name)
        .ok_or_else(|| LabelError::UnknownSession {
            session: name.to_string(),
            dataset: dataset.root.clone(),
            available: dataset.sessions.iter().map(|s| s.name.clone()).collect(),
        })?;
    let keypoints = predictions::read_session(&options.predictions, name)?.ok_or_else(|| {
        LabelError::NoPredictions {
            session: name.to_string(),
            folder: options.predictions.clone(),
        }
    })?;
    let names: Vec<String> = session.rig.names().iter().map(|n| n.to_string()).collect();
    let views = match &options.cameras {
        None => (0..names.len()).collect(),
        Some(wanted) => {
            let mut views = Vec::new();
            for camera in wanted {
                let view =
                    session
                        .rig
                        .index_of(camera)
                        .ok_or_else(|| LabelError::UnknownCamera {
                            camera: camera.clone(),
                            session: name.to_string(),
                            available: names.clone(),
                        })?;
                if !views.contains(&view) {
                    views.push(view);
                }
            }
            views
        }
    };
    if options.skeleton_3d && names.iter().any(|n| n == SKELETON_3D) {
        return Err(LabelError::Input(format!(
            "session {name:?} has a camera named {SKELETON_3D:?}, the name of the 3D video: \
             label it without --skeleton-3d, or into another folder"
        )));
    }
    let poses = &keypoints.poses;
    let cells = poses.positions.len();
    if let Some(confidence) = &keypoints.confidence {
        if confidence.len() != cells {
            return Err(LabelError::Input(format!(
                "{}: {} confidences for {} keypoint positions",
                keypoints.source.display(),
                confidence.len(),
                cells
            )));
        }
    }
    if let Some(&last) = poses.frames.iter().max() {
        if last >= session.frame_count {
            return Err(LabelError::VideoTooShort {
                session: name.to_string(),
                file: keypoints.source.clone(),
                last,
                frames: session.frame_count,
                what: shortest_recording(session),
            });
        }
    }
    let mut rows = vec![None; session.frame_count];
    for (row, &frame) in poses.frames.iter().enumerate() {
        rows[frame] = Some(row);
    }
    let opacities = opacities(&keypoints, &options.style);
    Ok(Plan {
        session,
        keypoints,
        views,
        rows,
        opacities,
    })
}

/// Writes the labelled videos of `dataset`'s sessions (all, or `options.sessions`) into
/// `options.out`; `progress(done, total)` counts frames written over all videos. `stop`, when
/// set (a Ctrl-C handler's flag), ends the work at the next frame, removing the unfinished
/// videos ([`LabelError::Interrupted`]).
pub fn write_labelled_videos(
    dataset: &Dataset,
    options: &LabelOptions,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<LabelledVideo>, LabelError> {
    let names: Vec<String> = match &options.sessions {
        Some(names) => {
            let mut unique: Vec<String> = Vec::new();
            for name in names {
                if !unique.contains(name) {
                    unique.push(name.clone());
                }
            }
            unique
        }
        None => dataset.sessions.iter().map(|s| s.name.clone()).collect(),
    };
    if names.is_empty() {
        return Err(LabelError::Input("no session to label".into()));
    }
    let plans = names
        .iter()
        .map(|name| plan(dataset, name, options))
        .collect::<Result<Vec<_>, _>>()?;
    for plan in &plans {
        check_sizes(plan, options.style.min_width)?;
    }
    if !data::video::ffmpeg_available() {
        return Err(LabelError::NoEncoder {
            out: options.out.clone(),
        });
    }
    files::output::check_folder_kind(&options.out, LABEL)?;
    let _lock = files::OutputLock::acquire(
        &options.out,
        LABEL,
        files::Contended::Wait(&mut |busy| eprintln!("waiting: {busy}")),
    )
    .map_err(files::OutputError::from)?;
    files::output::claim_folder(&options.out, LABEL)?;
    let total: usize = plans
        .iter()
        .map(|p| p.session.frame_count * (p.views.len() + usize::from(options.skeleton_3d)))
        .sum();
    let counter = AtomicUsize::new(0);
    let never = AtomicBool::new(false);
    let stop = stop.unwrap_or(&never);
    let mut written = Vec::new();
    progress(0, total);
    for plan in &plans {
        written.extend(label_session(
            dataset, plan, options, stop, &counter, total, progress,
        )?);
    }
    progress(total, total);
    Ok(written)
}

/// What one thread writes: a camera's video, or the 3D one.
#[derive(Clone, Copy)]
enum Job {
    Camera(usize),
    Skeleton3d,
}

/// Writes one session's videos, one thread per video; the calling thread reports progress.
fn label_session(
    dataset: &Dataset,
    plan: &Plan,
    options: &LabelOptions,
    stop: &AtomicBool,
    counter: &AtomicUsize,
    total: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<LabelledVideo>, LabelError> {
    let folder = options.out.join(&plan.session.name);
    std::fs::create_dir_all(&folder).map_err(|e| files::WriteError::new(&folder, e))?;
    files::remove_stale(&folder)?;
    let mut jobs: Vec<Job> = plan.views.iter().map(|&v| Job::Camera(v)).collect();
    if options.skeleton_3d {
        jobs.push(Job::Skeleton3d);
    }
    let failed = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let results: Vec<Result<LabelledVideo, LabelError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|&job| {
                let (failed, folder) = (&failed, &folder);
                scope.spawn(move || {
                    let halt = || stop.load(Ordering::SeqCst) || failed.load(Ordering::SeqCst);
                    let result = write_video(dataset, plan, options, job, folder, &halt, counter);
                    if result.is_err() {
                        failed.store(true, Ordering::SeqCst);
                    }
                    result
                })
            })
            .collect();
        while done.load(Ordering::SeqCst) < handles.len() {
            progress(counter.load(Ordering::SeqCst).min(total), total);
            let finished = handles.iter().filter(|h| h.is_finished()).count();
            done.store(finished, Ordering::SeqCst);
            if finished < handles.len() {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(LabelError::Input(format!(
                        "session {:?}: a labelling thread panicked",
                        plan.session.name
                    )))
                })
            })
            .collect()
    });
    // The first real error, rather than the "interrupted" of the threads it stopped.
    let mut videos = Vec::new();
    let mut interrupted = false;
    let mut first_error = None;
    for result in results {
        match result {
            Ok(video) => videos.push(video),
            Err(LabelError::Interrupted) => interrupted = true,
            Err(error) => {
                first_error.get_or_insert(error);
            }
        }
    }
    match (first_error, interrupted) {
        (Some(error), _) => Err(error),
        (None, true) => Err(LabelError::Interrupted),
        (None, false) => Ok(videos),
    }
}

/// Pixel of `point` in `camera`'s frame enlarged `factor` times; `None` behind the camera,
/// not finite, or far outside the picture (where lens distortion folds back).
fn pixel_of(camera: &Camera, point: &[f64; 3], factor: u32) -> Option<[f64; 2]> {
    if !point.iter().all(|c| c.is_finite()) {
        return None;
    }
    let pixel = camera.project(&Point3::from(*point))?;
    let [w, h] = camera.size.map(f64::from);
    let inside = (-w..2.0 * w).contains(&pixel.x) && (-h..2.0 * h).contains(&pixel.y);
    (inside && pixel.x.is_finite() && pixel.y.is_finite()).then(|| {
        [
            rescale_pixel(pixel.x, camera.size[0], camera.size[0] * factor),
            rescale_pixel(pixel.y, camera.size[1], camera.size[1] * factor),
        ]
    })
}

/// The marks of the keypoints of row `row` (`None`: no keypoints at this frame).
fn marks(plan: &Plan, row: usize, at: impl Fn(&[f64; 3]) -> Option<[f64; 2]>) -> Vec<Mark> {
    let j = plan.keypoints.poses.num_joints();
    plan.keypoints
        .poses
        .pose(row)
        .iter()
        .enumerate()
        .map(|(k, p)| Mark {
            at: at(p),
            colour: keypoint_colour(k),
            opacity: plan.opacities[row * j + k],
        })
        .collect()
}

/// `frame` enlarged `factor` times with the keypoints `marks` (pixels of the enlarged frame)
/// and the skeleton's `edges` drawn over it, discs sized by the picture.
pub fn label_frame(
    frame: &RgbImage,
    factor: u32,
    marks: &[Mark],
    edges: &[([usize; 2], f64)],
) -> RgbImage {
    let mut image = if factor > 1 {
        enlarge(frame, factor)
    } else {
        frame.clone()
    };
    let radius = radius_for(image.width().min(image.height()));
    draw_labels(&mut image, marks, edges, radius, EDGE_COLOUR);
    image
}

/// Streams one video of a session: a camera's frames with labels, or the 3D view; stops
/// (removing the unfinished video) once `halt()` says so: an interrupt, or another video of
/// the session failed.
fn write_video(
    dataset: &Dataset,
    plan: &Plan,
    options: &LabelOptions,
    job: Job,
    folder: &Path,
    halt: &dyn Fn() -> bool,
    counter: &AtomicUsize,
) -> Result<LabelledVideo, LabelError> {
    let session = plan.session;
    let fps = dataset.scene.fps;
    let edges = &plan.keypoints.drawn_edges()[..];
    let frames = session.frame_count;
    let (camera_name, path, size) = match job {
        Job::Camera(view) => {
            let camera = &session.rig.cameras()[view];
            let factor = enlargement(camera.size[0], options.style.min_width);
            (
                Some(camera.name.clone()),
                folder.join(format!("{}.mp4", camera.name)),
                camera.size.map(|s| s * factor),
            )
        }
        Job::Skeleton3d => {
            let side = options.style.size_3d.max(16).div_ceil(2) * 2;
            (
                None,
                folder.join(format!("{SKELETON_3D}.mp4")),
                [side, side],
            )
        }
    };
    let mut writer = VideoWriter::spawn(&path, size, fps, OddSize::PadWhite)?;
    match job {
        Job::Camera(view) => {
            let camera = &session.rig.cameras()[view];
            let factor = size[0] / camera.size[0].max(1);
            for t in 0..frames {
                if halt() {
                    return Err(LabelError::Interrupted);
                }
                let frame = session
                    .load_frame(view, t)
                    .map_err(|source| LabelError::Frame {
                        session: session.name.clone(),
                        camera: camera.name.clone(),
                        frame: t,
                        source: Box::new(source),
                    })?;
                if [frame.width(), frame.height()] != camera.size {
                    return Err(LabelError::Input(format!(
                        "session {:?}, camera {}, frame {t}: the frame is {}x{} pixels, the \
                         calibration {}x{}",
                        session.name,
                        camera.name,
                        frame.width(),
                        frame.height(),
                        camera.size[0],
                        camera.size[1]
                    )));
                }
                let marks = match plan.rows[t] {
                    Some(row) => marks(plan, row, |p| pixel_of(camera, p, factor)),
                    None => Vec::new(),
                };
                writer.push(&label_frame(&frame, factor, &marks, edges))?;
                counter.fetch_add(1, Ordering::SeqCst);
            }
        }
        Job::Skeleton3d => {
            let up = turn::up_direction(session.rig.cameras());
            let table = turn::Turntable::new(
                &plan.keypoints.poses,
                up,
                size[0],
                options.style.turn_seconds * fps,
            );
            let radius = radius_for(size[0]) * 1.2;
            for t in 0..frames {
                if halt() {
                    return Err(LabelError::Interrupted);
                }
                let image = match plan.rows[t] {
                    Some(row) => table.render(
                        t,
                        plan.keypoints.poses.pose(row),
                        &marks(plan, row, |_| None),
                        edges,
                        radius,
                        EDGE_COLOUR,
                    ),
                    None => table.render(t, &[], &[], &[], radius, EDGE_COLOUR),
                };
                writer.push(&image)?;
                counter.fetch_add(1, Ordering::SeqCst);
            }
        }
    }
    let path = writer.finish()?;
    Ok(LabelledVideo {
        session: session.name.clone(),
        camera: camera_name,
        path,
        frames,
        size,
    })
}

/// Labelled videos of a run's predictions: which run, data, predictions and output.
#[derive(Clone, Debug)]
pub struct LabelRun {
    /// The run folder.
    pub run: PathBuf,
    /// The dataset (default: the one the predictions manifest names, else the run's).
    pub data: Option<PathBuf>,
    /// How to open it (default: as the run was trained).
    pub data_options: Option<OpenOptions>,
    /// The predictions folder (default: `RUN/predictions`).
    pub predictions: Option<PathBuf>,
    /// The output folder (default: `RUN/videos-labeled`).
    pub out: Option<PathBuf>,
    /// Sessions (default: all of the dataset's).
    pub sessions: Option<Vec<String>>,
    /// Cameras (default: all).
    pub cameras: Option<Vec<String>>,
    /// Also the 3D skeleton turning.
    pub skeleton_3d: bool,
    /// How the labels look.
    pub style: LabelStyle,
}

/// What [`label_run`] wrote.
#[derive(Clone, Debug)]
pub struct LabelSummary {
    /// The output folder.
    pub out: PathBuf,
    /// The videos, session by session.
    pub videos: Vec<LabelledVideo>,
    /// What opening the data noted.
    pub notes: Vec<String>,
}

/// Opens the dataset of a run's predictions (as the run was trained: its scene kept) and
/// writes the labelled videos ([`write_labelled_videos`]); `announce(notes)` is told what
/// opening the data noted before the first frame.
pub fn label_run(
    request: &LabelRun,
    announce: &mut dyn FnMut(&[String]),
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<LabelSummary, LabelError> {
    let paths = RunPaths::new(&request.run);
    let config = RunConfig::read(&request.run)?;
    let predictions = request
        .predictions
        .clone()
        .unwrap_or_else(|| paths.predictions.clone());
    let data_root = request
        .data
        .clone()
        .or_else(|| Manifest::read(&predictions).ok().map(|m| m.data));
    let source = config.dataset(data_root.as_deref(), request.data_options.as_ref());
    let mut dataset = source.open()?;
    let notes = std::mem::take(&mut dataset.warnings);
    announce(&notes);
    let out = request
        .out
        .clone()
        .unwrap_or_else(|| request.run.join(DEFAULT_FOLDER));
    let options = LabelOptions {
        predictions,
        out: out.clone(),
        sessions: request.sessions.clone(),
        cameras: request.cameras.clone(),
        skeleton_3d: request.skeleton_3d,
        style: request.style.clone(),
    };
    let videos = write_labelled_videos(&dataset, &options, stop, progress)?;
    Ok(LabelSummary { out, videos, notes })
}
