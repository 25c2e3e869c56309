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
use crate::readers::scene_estimate::{self, SceneInputs};
use crate::readers::{
    check_split, check_truth_frames, dataset_rig, fit_rig, keep_session, no_sessions,
    sorted_entries, truth_before, Layout,
};
use crate::video::{FrameCache, VideoStream};
use geometry::{Camera, Rig};
use pose::read_pose_csv;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Folders deeper than this under the project are not searched for videos.
const MAX_DEPTH: usize = 8;

pub(crate) fn open(
    root: &Path,
    options: &OpenOptions,
    layout: Layout,
) -> Result<Dataset, DataError> {
    let config = anipose_config::read(&root.join(project::CONFIG))?;
    let mut folders = Vec::new();
    video_folders(root, &config, 0, false, &mut folders)?;
    if folders.is_empty() {
        return Err(DataError::layout(
            root,
            format!(
                "no `{}` folder with videos under the project",
                config.videos_raw
            ),
        ));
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
                open_session(
                    root,
                    name.clone(),
                    &rigs[&calibration],
                    &calibration,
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
    let mut split = project::read_split(root)?;
    check_split(root, &mut split, &sessions, options, &mut warnings)?;
    let rig = dataset_rig(&sessions, &mut warnings);
    let fps = match &sessions[0].source {
        FrameSource::Video(video) => video.views[0].stream.fps(),
        FrameSource::ImageFolders { .. } => 0.0,
    };
    let scene = scene_estimate::derive(&SceneInputs {
        overrides: config.scene.as_ref(),
        cube_side: options.cube_side,
        rig: &rig,
        fps,
        units: "calibration units",
        truths: sessions
            .iter()
            .filter_map(|s| s.ground_truth.as_ref())
            .collect(),
    });
    Ok(Dataset {
        root: root.to_path_buf(),
        layout,
        rig,
        sessions,
        split,
        scene,
        warnings,
    })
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
    let rig = geometry::calib::anipose::read(path).map_err(|e| DataError::Calibration {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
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
            Some(&[x, y, w, h]) => c.cropped(x, y, w, h),
            None => c.clone(),
        })
        .collect();
    Rig::new(cameras).map_err(|name| DataError::Calibration {
        path: path.to_path_buf(),
        message: format!("duplicate camera {name}"),
    })
}

#[allow(clippy::too_many_arguments)]
fn open_session(
    root: &Path,
    name: String,
    rig: &Rig,
    calibration: &Path,
    videos: &BTreeMap<String, PathBuf>,
    options: &OpenOptions,
    cache: &FrameCache,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    for (camera, path) in videos {
        if rig.get(camera).is_none() {
            return Err(DataError::layout(
                path,
                format!(
                    "video of camera {camera}, which {} does not have (it has {:?})",
                    calibration.display(),
                    rig.names()
                ),
            ));
        }
    }
    if rig.len() < 2 {
        return Err(DataError::Calibration {
            path: calibration.to_path_buf(),
            message: format!("needs at least 2 cameras, has {}", rig.len()),
        });
    }
    let mut paths = Vec::with_capacity(rig.len());
    for camera in rig.names() {
        paths.push(videos.get(camera).ok_or_else(|| DataError::Calibration {
            path: calibration.to_path_buf(),
            message: format!(
                "camera {camera} has no video for session {name} (videos found: {:?})",
                videos.values().collect::<Vec<_>>()
            ),
        })?);
    }
    let streams: Vec<VideoStream> = paths
        .par_iter()
        .map(|path| VideoStream::open(std::slice::from_ref(*path)))
        .collect::<Result<_, _>>()?;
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
    let sizes: Vec<[u32; 2]> = streams.iter().map(VideoStream::size).collect();
    let rig = fit_rig(rig, &sizes, options.size, calibration)?;
    let truth_path = project::ground_truth_path(root, &name);
    let ground_truth = if truth_path.is_file() {
        let mut truth = read_pose_csv(&truth_path)?;
        let longest = counts.iter().copied().max().unwrap_or(0);
        check_truth_frames(&truth, longest, &truth_path, &name)?;
        if truth.frames.iter().any(|&f| f >= frame_count) {
            truth = truth_before(&truth, frame_count);
            warnings.push(format!(
                "{}: ground truth cut to the common first {frame_count} frames",
                truth_path.display()
            ));
        }
        Some(truth)
    } else {
        None
    };
    Ok(Session {
        name,
        frame_count,
        ground_truth,
        rig,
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
