//! Anipose projects: videos in `videos-raw` folders anywhere under the project (anipose's
//! `<session>/videos-raw/<trial>-<cam>.mp4` and bkind3d's `videos-raw/<session>/<cam>.mp4`),
//! camera and trial names taken from the file stem with `cam_regex`, and the calibration
//! `calibration/calibration.toml` of the nearest folder at or above the videos, up to the
//! project root, as anipose looks for it. Cropped videos (`offset`) get cropped cameras.

use crate::dataset::{Dataset, Session};
use crate::error::DataError;
use crate::frame_source::{FrameSource, VideoFrames, VideoView};
use crate::options::OpenOptions;
use crate::project;
use crate::readers::anipose_config::{self, AniposeConfig};
use crate::readers::ending::{finish, no_sessions, Read, SceneFrom, SplitFrom};
use crate::readers::{fit_rig, keep_session, sorted_entries, Layout};
use crate::truth::GroundTruth;
use crate::video::{FrameCache, VideoStream};
use geometry::rig::DuplicateCamera;
use geometry::{Camera, Rig};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Folders deeper than this under the project are not searched for videos.
const MAX_DEPTH: usize = 8;

/// Opens the anipose project at `root` as `layout` (anipose, or synthetic from its videos).
pub(crate) fn open(
    root: &Path,
    options: &OpenOptions,
    layout: Layout,
) -> Result<Dataset, DataError> {
    let config = anipose_config::read(&root.join(project::CONFIG))?;
    let mut folders = Vec::new();
    video_folders(root, &config, 0, false, &mut folders)?;
    if folders.is_empty() {
        return Err(no_videos(root, &config));
    }
    let cache = FrameCache::new(options.cache_bytes);
    let mut rigs: HashMap<PathBuf, Rig> = HashMap::new();
    let mut warnings = Vec::new();
    let mut sessions = Vec::new();
    for folder in &folders {
        for (trial, videos) in trials(folder, &config, &mut warnings)? {
            let name = session_name(root, folder, &trial, &config);
            let session = find_calibration(root, folder, &config).and_then(|calibration| {
                if !rigs.contains_key(&calibration) {
                    let rig = read_rig(&calibration, &config)?;
                    rigs.insert(calibration.clone(), rig);
                }
                let calibrated = Calibrated {
                    path: &calibration,
                    rig: &rigs[&calibration],
                };
                open_session(
                    root,
                    name.clone(),
                    &calibrated,
                    &videos,
                    options,
                    &cache,
                    &mut warnings,
                )
            });
            keep_session(session, &name, options, &mut sessions, &mut warnings)?;
        }
    }
    if sessions.is_empty() {
        return Err(no_sessions(root, &warnings));
    }
    finish(Read {
        root,
        layout,
        options,
        sessions,
        warnings,
        split: SplitFrom::File,
        scene: SceneFrom::Derived {
            overrides: config.scene.as_ref(),
            units: None,
            fps: None,
            cube_side: None,
            frame_gap_s: None,
        },
    })
}

/// The error of a project without any video: what is missing, said for the layout the
/// folder looks like (a synthetic dataset's frames or calibration, or an anipose project's
/// videos).
fn no_videos(root: &Path, config: &AniposeConfig) -> DataError {
    let frames = root.join(project::FRAMES);
    let calibration = root.join(project::CALIBRATION);
    if frames.is_dir() && !calibration.is_file() {
        return DataError::layout(
            &calibration,
            format!(
                "missing: the frames in {} need the calibration of their cameras here",
                frames.display()
            ),
        );
    }
    if calibration.is_file() && !frames.is_dir() {
        return DataError::layout(
            &frames,
            format!(
                "missing, and there is no `{}` folder with videos under {} either: \
                 expected frames/<session>/<camera>/*.png or videos-raw/<session>/<camera>.mp4",
                config.videos_raw,
                root.display()
            ),
        );
    }
    DataError::layout(
        root,
        format!(
            "no `{}` folder with videos under the project, no frames/ folder and no \
             calibration/calibration.toml: nothing to read",
            config.videos_raw
        ),
    )
}

/// Folders under `dir` that hold videos and lie inside a `videos-raw` folder, natural order.
fn video_folders(
    dir: &Path,
    config: &AniposeConfig,
    depth: usize,
    inside_raw: bool,
    found: &mut Vec<PathBuf>,
) -> Result<(), DataError> {
    if inside_raw && !sorted_entries(dir, |p| p.is_file() && config.is_video(p))?.is_empty() {
        found.push(dir.to_path_buf());
    }
    if depth >= MAX_DEPTH {
        return Ok(());
    }
    for name in sorted_entries(dir, |p| p.is_dir())? {
        if name.starts_with('.') || name == config.calibration_results {
            continue;
        }
        let raw = inside_raw || name == config.videos_raw;
        video_folders(&dir.join(&name), config, depth + 1, raw, found)?;
    }
    Ok(())
}

/// The videos of `folder` grouped by trial: trial -> camera -> file.
fn trials(
    folder: &Path,
    config: &AniposeConfig,
    warnings: &mut Vec<String>,
) -> Result<BTreeMap<String, BTreeMap<String, PathBuf>>, DataError> {
    let mut trials: BTreeMap<String, BTreeMap<String, PathBuf>> = BTreeMap::new();
    for file in sorted_entries(folder, |p| p.is_file() && config.is_video(p))? {
        let path = folder.join(&file);
        let Some((trial, camera)) = config.trial_and_camera(&path) else {
            warnings.push(format!(
                "{}: ignored, cam_regex {:?} finds no camera name in it",
                path.display(),
                config.cam_regex.as_str()
            ));
            continue;
        };
        let cameras = trials.entry(trial).or_default();
        if let Some(other) = cameras.insert(camera.clone(), path.clone()) {
            return Err(DataError::layout(
                &path,
                format!("camera {camera} again (also {})", other.display()),
            ));
        }
    }
    Ok(trials)
}

/// `<folder relative to root, without the videos-raw part>/<trial>`.
fn session_name(root: &Path, folder: &Path, trial: &str, config: &AniposeConfig) -> String {
    let mut parts: Vec<String> = folder
        .strip_prefix(root)
        .unwrap_or(folder)
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .filter(|c| c != &config.videos_raw)
        .collect();
    if !trial.is_empty() {
        parts.push(trial.to_string());
    }
    if parts.is_empty() {
        "session".into()
    } else {
        parts.join("/")
    }
}

/// `calibration/calibration.toml` in `folder` or the nearest folder above it, up to `root`.
fn find_calibration(
    root: &Path,
    folder: &Path,
    config: &AniposeConfig,
) -> Result<PathBuf, DataError> {
    for dir in folder.ancestors() {
        let candidate = dir
            .join(&config.calibration_results)
            .join("calibration.toml");
        if candidate.is_file() {
            return Ok(candidate);
        }
        if dir == root {
            break;
        }
    }
    Err(DataError::layout(
        folder,
        format!(
            "no {}/calibration.toml here or in any folder above it up to {}",
            config.calibration_results,
            root.display()
        ),
    ))
}

/// The calibration's cameras, cropped where the config gives an offset.
fn read_rig(path: &Path, config: &AniposeConfig) -> Result<Rig, DataError> {
    let rig = geometry::calib::anipose::read(path).map_err(|e| DataError::calibration(path, e))?;
    for name in config.offsets.keys() {
        if rig.get(name).is_none() {
            return Err(DataError::Toml {
                path: config.path.clone(),
                message: format!(
                    "[cameras.{name}] offset names a camera that {} does not have ({:?})",
                    path.display(),
                    rig.names()
                ),
            });
        }
    }
    let cameras: Vec<Camera> = rig
        .cameras()
        .iter()
        .map(|c| match config.offsets.get(&c.name) {
            Some(&[x, y, w, h]) => c.cropped(i64::from(x), i64::from(y), w, h),
            None => c.clone(),
        })
        .collect();
    Rig::new(cameras).map_err(|DuplicateCamera(name)| {
        DataError::calibration_content(path, format!("duplicate camera {name}"))
    })
}

/// A calibration file and its cameras.
struct Calibrated<'a> {
    path: &'a Path,
    rig: &'a Rig,
}

/// Refuses cameras of one session recorded at different frame rates (frames are matched by
/// index across the views, so they would show different moments).
fn check_frame_rates(streams: &[VideoStream]) -> Result<(), DataError> {
    let Some(first) = streams.first() else {
        return Ok(());
    };
    for stream in &streams[1..] {
        if (stream.fps() - first.fps()).abs() > 1e-3 * first.fps() {
            return Err(DataError::Video {
                path: stream.chunks()[0].path.clone(),
                message: format!(
                    "runs at {} fps, but {} runs at {} fps: every camera of a session must \
                     have one frame rate (frames are matched by number across the cameras)",
                    stream.fps(),
                    first.chunks()[0].path.display(),
                    first.fps()
                ),
            });
        }
    }
    Ok(())
}

/// Session `name` of the videos `videos` (camera -> file) filmed by the cameras of
/// `calibration`: one video per camera, cut to their common length, with the ground truth
/// of `ground-truth/<name>.csv` when there is one.
fn open_session(
    root: &Path,
    name: String,
    calibration: &Calibrated,
    videos: &BTreeMap<String, PathBuf>,
    options: &OpenOptions,
    cache: &FrameCache,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    let paths = video_paths(&name, calibration, videos)?;
    let streams: Vec<VideoStream> = paths
        .par_iter()
        .map(|path| VideoStream::open(std::slice::from_ref(*path)))
        .collect::<Result<_, _>>()?;
    check_frame_rates(&streams)?;
    let (frame_count, longest) = common_length(&name, calibration.rig, &streams, warnings);
    let sizes: Vec<[u32; 2]> = streams.iter().map(VideoStream::size).collect();
    let rig = fit_rig(calibration.rig, &sizes, options.size, calibration.path)?;
    for ((camera, size), path) in calibration.rig.cameras().iter().zip(&sizes).zip(&paths) {
        if camera.size != *size {
            warnings.push(format!(
                "{}: the video is {}x{}, but {} calibrates camera {} at {}x{}: its intrinsics \
                 are scaled to the video (right only if the video was resized, not cropped)",
                path.display(),
                size[0],
                size[1],
                calibration.path.display(),
                camera.name,
                camera.size[0],
                camera.size[1]
            ));
        }
    }
    let truth = GroundTruth::csv_if_present(
        &project::ground_truth_path(root, &name),
        frame_count,
        longest,
    );
    Ok(Session {
        name,
        frame_count,
        truth,
        rig,
        calibration: calibration.path.to_path_buf(),
        track: None,
        source: FrameSource::Video(VideoFrames {
            views: streams
                .into_iter()
                .map(|stream| VideoView {
                    stream,
                    frames: None,
                })
                .collect(),
            size: options.size,
            cache: cache.clone(),
        }),
    })
}

/// The video of every camera of the calibration, in rig order; an error for a video of a
/// camera it does not have, fewer than 2 cameras, or a camera without video.
fn video_paths<'a>(
    name: &str,
    calibration: &Calibrated,
    videos: &'a BTreeMap<String, PathBuf>,
) -> Result<Vec<&'a PathBuf>, DataError> {
    let Calibrated { path: file, rig } = calibration;
    for (camera, path) in videos {
        if rig.get(camera).is_none() {
            return Err(DataError::layout(
                path,
                format!(
                    "video of camera {camera}, which {} does not have (it has {:?})",
                    file.display(),
                    rig.names()
                ),
            ));
        }
    }
    if rig.len() < 2 {
        return Err(DataError::calibration_content(
            *file,
            format!("needs at least 2 cameras, has {}", rig.len()),
        ));
    }
    rig.names()
        .into_iter()
        .map(|camera| {
            videos.get(camera).ok_or_else(|| {
                DataError::calibration_content(
                    *file,
                    format!(
                        "camera {camera} has no video for session {name} (videos found: {:?})",
                        videos.values().collect::<Vec<_>>()
                    ),
                )
            })
        })
        .collect()
}

/// `(shortest, longest)` frame count of the session's videos, with a warning when they
/// differ (the session keeps their common first frames).
fn common_length(
    name: &str,
    rig: &Rig,
    streams: &[VideoStream],
    warnings: &mut Vec<String>,
) -> (usize, usize) {
    let counts: Vec<usize> = streams.iter().map(VideoStream::frame_count).collect();
    let frame_count = counts.iter().copied().min().unwrap_or(0);
    if counts.iter().any(|&c| c != frame_count) {
        let listing: Vec<String> = rig
            .names()
            .iter()
            .zip(&counts)
            .map(|(c, n)| format!("{c}: {n}"))
            .collect();
        warnings.push(format!(
            "session {name}: the videos have different lengths ({}); using their common first {frame_count} frames",
            listing.join(", ")
        ));
    }
    (frame_count, counts.iter().copied().max().unwrap_or(0))
}
