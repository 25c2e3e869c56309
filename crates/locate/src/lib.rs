//! Label-free localisation of the moving subject in a calibrated multi-view recording: where
//! the animal or person is in every frame, how big it is, and the side of a cube centred on
//! it that holds the whole body (for a subject-centred volume instead of a room-sized one).
//!
//! Nothing here reads ground truth. Per view, a background is the per-pixel median of frames
//! sampled over the session ([`background`]); per frame and view the foreground is the
//! thresholded difference to it without cast shadows, opened, and its largest component
//! gives a 2D centre, area, bounding box and confidence ([`foreground`]); the centres are
//! triangulated with the weighted DLT, dropping views whose residual is too large for their
//! foreground ([`triangulation`]); the per-frame centres are median-filtered, averaged and
//! interpolated over gaps ([`smooth`]); the bounding boxes back-projected at the subject's
//! depth give its size and the suggested cube ([`size`]). The result is a [`SubjectTrack`]
//! (`data::track`, CSV on disk, where datasets read it back) and a picture of it ([`picture`]).
//!
//! Measured on the synthetic rodent (`tests/locate.rs`: 2 sessions x 120 frames, 4 cameras,
//! 128 px), the median distance to the mean of the true joints is 8.2 / 7.4 / 16.5 mm in
//! arenas of 500 / 1000 / 2000 mm (1.6 / 0.7 / 0.8 % of the side). What remains is mostly
//! the difference between the body's visible bulk and the joints' mean (legs and tail hold
//! many joints but few pixels) and, in the 2000 mm arena, pixel quantization (a rat about
//! 15 pixels long).
//!
//! Frames are streamed: besides the sampled background frames (at the work size), only
//! one small result per processed frame is kept. Image folders are read several frames at a
//! time in parallel; videos frame by frame in order (views in parallel), so their decoders
//! never seek. The work can be split over the tasks of a cluster array job and merged into
//! the same tracks ([`shard`]).
//!
//! Assumptions: static cameras and scene, one moving subject, and a subject that moves
//! enough that every pixel shows the empty scene in more than half of the sampled frames,
//! or that, when it rests in one place for longer, rests still enough that no view finds it
//! against the plain median ([`subject_free`] then leaves it out of the background). A
//! subject that moves a little all the time it rests leaves a ghost in the background and
//! is found only when it leaves that place.
//!
//! The subject of a tiny synthetic recording, found in every frame without labels:
//!
//! ```
//! use locate::{locate_session, LocateOptions};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let root = dir.path().join("rodent");
//! let config = synth::SynthConfig {
//!     realism: synth::Realism::clean(),
//!     sessions: 2,
//!     frames: Some(30),
//!     cameras: 3,
//!     size: [64, 64],
//!     arena: Some(500.0),
//!     ..synth::SynthConfig::default()
//! };
//! synth::generate(&config, &root, false, &|_, _| {}).unwrap();
//! let dataset = data::Dataset::open(&root).unwrap();
//!
//! let track = locate_session(&dataset.sessions[0], &LocateOptions::default(), &mut |_, _| {})
//!     .unwrap();
//! assert_eq!((track.len(), track.processed), (30, 30));
//! assert!(track.measured > 20);
//! // The centre stays inside the 500 mm arena, above its floor.
//! assert!(track.centres.iter().all(|c| c[0].abs() < 250.0 && c[1].abs() < 250.0 && c[2] > 0.0));
//! ```

#![warn(missing_docs)]

pub mod background;
pub mod components;
pub mod distance;
pub mod foreground;
pub mod light;
pub mod morphology;
pub mod options;
pub mod picture;
pub mod residual_picture;
pub mod residuals;
pub mod session_backgrounds;
pub mod shard;
pub mod size;
pub mod smooth;
pub mod subject_free;
pub mod threshold;
pub mod triangulation;

pub use background::Background;
pub use foreground::{detect, ViewDetection};
pub use options::{CentreMethod, LocateOptions, ShadowModel, ThresholdMethod};
pub use picture::{draw_track, track_picture};
pub use session_backgrounds::{backgrounds_of_views, estimate_backgrounds};
pub use triangulation::{triangulate_frame, Triangulated};

use data::dataset::{Dataset, Session};
use data::track::{track_path, SubjectTrack};
use data::DataError;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Frames of an image-folder session measured in parallel at a time.
const IMAGE_BATCH: usize = 16;

/// Every view's detection in frame `t` of `session` (decoded in parallel, one per view of
/// `backgrounds`) and their triangulation (`None`: no usable measurement).
pub fn measure_frame(
    session: &Session,
    backgrounds: &[Background],
    options: &LocateOptions,
    t: usize,
) -> Result<(Vec<Option<ViewDetection>>, Option<Triangulated>), DataError> {
    let detections = backgrounds
        .par_iter()
        .enumerate()
        .map(|(view, background)| {
            let image = session.load_frame(view, t)?;
            background::check_size(session, view, t, &image)?;
            Ok(detect(&image, background, options))
        })
        .collect::<Result<Vec<_>, DataError>>()?;
    let triangulated = triangulate_frame(session.rig.cameras(), &detections, options);
    Ok((detections, triangulated))
}

/// The frames [`locate_session`] measures: every `frame_step`-th from 0, and the last frame.
pub fn processed_frames(frame_count: usize, frame_step: usize) -> Vec<usize> {
    let mut frames: Vec<usize> = (0..frame_count).step_by(frame_step.max(1)).collect();
    if let Some(&last) = frames.last() {
        if last + 1 < frame_count {
            frames.push(frame_count - 1);
        }
    }
    frames
}

/// One processed frame's result: centre, confidence, size.
pub(crate) type Measurement = Option<([f64; 3], f64, f64)>;

/// Localises the subject in every frame of `session` (see the module documentation).
///
/// `progress(done, total)` is called as frame sets are read: first the
/// `options.background_frames` sampled for the background, then the processed frames.
///
/// A session in which no processed frame has a usable measurement (nothing moves, or the
/// moving thing is never seen consistently by two views) is an error
/// ([`DataError::Layout`] naming the session), not a made-up constant track.
pub fn locate_session(
    session: &Session,
    options: &LocateOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SubjectTrack, DataError> {
    locate_session_until(session, options, &AtomicBool::new(false), progress)
}

/// [`locate_session`] that gives up when `stop` is set (checked between batches of frames):
/// the error is an I/O error of kind `Interrupted` naming the session.
pub fn locate_session_until(
    session: &Session,
    options: &LocateOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SubjectTrack, DataError> {
    options.validate()?;
    let frames = processed_frames(session.frame_count, options.frame_step);
    let total = frame_sets_read(session, options, &frames);
    let (measurements, thresholds) =
        measure_session(session, options, &frames, stop, &mut |n| progress(n, total))?;
    track_from_measurements(session, &frames, &measurements, &thresholds, options)
}

/// Frame sets [`measure_session`] reads for `frames` of `session`: the background samples,
/// then the frames.
pub(crate) fn frame_sets_read(
    session: &Session,
    options: &LocateOptions,
    frames: &[usize],
) -> usize {
    background::sample_frames(session.frame_count, options.background_frames).len() + frames.len()
}

/// The measurements of `frames` of `session` against its backgrounds (estimated here from
/// frames sampled over the whole session, so any subset of its frames is measured as
/// [`locate_session`] measures it) and each view's foreground threshold; `progress(done)`
/// counts the frame sets read ([`frame_sets_read`]). A set `stop` ends it between batches
/// of frames (an I/O error of kind `Interrupted`).
pub(crate) fn measure_session(
    session: &Session,
    options: &LocateOptions,
    frames: &[usize],
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize),
) -> Result<(Vec<Measurement>, Vec<f64>), DataError> {
    check_views(session)?;
    let samples = background::sample_frames(session.frame_count, options.background_frames).len();
    let backgrounds = estimate_backgrounds(session, options)?;
    progress(samples);
    let measurements = measure_frames(session, &backgrounds, options, frames, stop, &mut |n| {
        progress(samples + n)
    })?;
    Ok((
        measurements,
        backgrounds.iter().map(|b| b.threshold).collect(),
    ))
}

/// Checks `session` has a camera per view and at least 2 views.
fn check_views(session: &Session) -> Result<(), DataError> {
    let views = session.view_count();
    if views != session.rig.len() {
        return Err(DataError::session(
            &session.name,
            format!("{views} views of frames but {} cameras", session.rig.len()),
        ));
    }
    if views < 2 {
        return Err(DataError::session(
            &session.name,
            format!("localisation needs at least 2 views, it has {views}"),
        ));
    }
    Ok(())
}

/// The measurements of frames `frames` of `session` against `backgrounds`, in order;
/// `progress(done)` counts them. A set `stop` ends it between batches with an I/O error of
/// kind `Interrupted` naming the session.
fn measure_frames(
    session: &Session,
    backgrounds: &[Background],
    options: &LocateOptions,
    frames: &[usize],
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize),
) -> Result<Vec<Measurement>, DataError> {
    let batch = if session.is_video() { 1 } else { IMAGE_BATCH };
    let mut measurements: Vec<Measurement> = Vec::with_capacity(frames.len());
    for chunk in frames.chunks(batch) {
        if stop.load(Ordering::SeqCst) {
            return Err(DataError::io(
                std::path::Path::new(&session.name),
                std::io::Error::new(std::io::ErrorKind::Interrupted, "stopped before the end"),
            ));
        }
        let results = chunk
            .par_iter()
            .map(|&t| {
                let (_, triangulated) = measure_frame(session, backgrounds, options, t)?;
                Ok(triangulated.map(|m| (m.point, m.confidence, m.size)))
            })
            .collect::<Result<Vec<Measurement>, DataError>>()?;
        measurements.extend(results);
        progress(measurements.len());
    }
    Ok(measurements)
}

/// Smooths, fills and sizes the measurements of `frames` into a track (`thresholds`: each
/// view's foreground threshold, named when nothing was found).
fn track_from_measurements(
    session: &Session,
    frames: &[usize],
    measurements: &[Measurement],
    thresholds: &[f64],
    options: &LocateOptions,
) -> Result<SubjectTrack, DataError> {
    let mut known = Vec::new();
    let mut points = Vec::new();
    let mut sizes = Vec::new();
    let mut confidence = vec![0.0; session.frame_count];
    for (&t, m) in frames.iter().zip(measurements) {
        if let Some((point, c, size)) = m {
            known.push(t);
            points.push(*point);
            sizes.push(*size);
            confidence[t] = *c;
        }
    }
    if known.is_empty() {
        let thresholds: Vec<String> = thresholds.iter().map(|t| format!("{t:.0}")).collect();
        return Err(DataError::layout(
            &session.name,
            format!(
                "no moving subject found: none of the {} processed frames has a foreground seen \
                 consistently by 2 or more of the {} views (foreground thresholds per view: {} \
                 grey levels); is anything moving in this session?",
                frames.len(),
                session.view_count(),
                thresholds.join(", ")
            ),
        ));
    }
    let smoothed = smooth::moving_average(
        &smooth::median_filter(&points, options.median_window),
        options.mean_window,
    );
    let centres = smooth::fill_gaps(&known, &smoothed, session.frame_count);
    let estimate = size::estimate_size(&sizes, options);
    let (extent_min, extent_max) = size::extent(&centres).unwrap_or(([f64::NAN; 3], [f64::NAN; 3]));
    Ok(SubjectTrack {
        session: session.name.clone(),
        frames: (0..session.frame_count).collect(),
        centres,
        confidence,
        size: estimate.as_ref().map_or(0.0, |e| e.size),
        suggested_side: estimate.as_ref().map_or(0.0, |e| e.suggested_side),
        extent_min,
        extent_max,
        measured: known.len(),
        processed: frames.len(),
        frame_step: options.frame_step,
    })
}

/// [`locate_session`] for every session of `dataset`, in order; `progress(session, done,
/// total)` reports each session's frame sets.
pub fn locate_dataset(
    dataset: &Dataset,
    options: &LocateOptions,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Vec<SubjectTrack>, DataError> {
    dataset
        .sessions
        .iter()
        .map(|session| {
            locate_session(session, options, &mut |done, total| {
                progress(&session.name, done, total)
            })
        })
        .collect()
}

/// Runs the localiser on every session of the dataset at `root` (opened with `options`) that
/// has no track yet and writes the tracks to `options.tracks`, else `root/bkind3d-locate/`
/// (where datasets look for them); returns the sessions located. `progress(session, done,
/// total)` reports each session's frame sets.
pub fn locate_missing(
    root: &std::path::Path,
    options: &data::OpenOptions,
    locate: &LocateOptions,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Vec<String>, DataError> {
    let dataset = Dataset::open_with(root, options)?;
    let dir = options
        .tracks
        .clone()
        .unwrap_or_else(|| root.join(data::project::TRACKS));
    let mut tracks = Vec::new();
    for session in dataset.sessions.iter().filter(|s| s.track.is_none()) {
        tracks.push(locate_session(session, locate, &mut |done, total| {
            progress(&session.name, done, total)
        })?);
    }
    if tracks.is_empty() {
        return Ok(Vec::new());
    }
    let _lock = files::OutputLock::acquire(
        &dir,
        LOCATE,
        files::Contended::Wait(&mut |busy| eprintln!("waiting: {busy}")),
    )
    .map_err(files::OutputError::from)?;
    adopt_unmarked(&dir)?;
    files::output::claim_folder(&dir, LOCATE)?;
    let mut written = Vec::new();
    for track in &tracks {
        let path = track_path(&dir, &track.session);
        track.write_csv(&path)?;
        written.push(path.strip_prefix(&dir).unwrap_or(&path).to_path_buf());
    }
    files::output::record_files(&dir, LOCATE, &written)?;
    Ok(tracks.into_iter().map(|t| t.session).collect())
}

/// The command whose marker a tracks folder carries.
pub const LOCATE: &str = "locate";

/// Marks a tracks folder written before folders carried markers as `locate`'s, when every
/// file in it is a subject track (`<session>.csv` starting as the localiser writes it) or the
/// picture of one (`<session>.png` beside its track).
pub fn adopt_unmarked(dir: &std::path::Path) -> Result<(), files::OutputError> {
    let is_track = |path: &std::path::Path| {
        std::fs::read_to_string(path).is_ok_and(|t| t.starts_with(data::track::MAGIC))
    };
    files::output::adopt_unmarked(dir, LOCATE, |f| match f.extension() {
        Some(e) if e == "csv" => is_track(&dir.join(f)),
        Some(e) if e == "png" => is_track(&dir.join(f).with_extension("csv")),
        _ => false,
    })?;
    Ok(())
}
