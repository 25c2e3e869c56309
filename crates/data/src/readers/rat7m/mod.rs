//! Rat7M: per recording day `mocap-sX-dY.mat` (the `cameras` struct read by
//! `geometry::calib::rat7m`, each camera with a `frame` array giving the video frame of every
//! mocap sample; `mocap`, a struct of 20 markers, each `[T, 3]` in mm, NaN where missing) and
//! videos `sX-dY-cameraN-START.mp4` (anywhere up to two folders below the root) holding
//! frames START.. of camera N in 3500-frame chunks, played in START order. `frame` values
//! are 0-based video frame indices (the first chunk starts at 0). Session frame `t` is the
//! `t`-th kept mocap sample (every `rat7m_frame_step`-th one whose frame exists in every
//! camera's videos).

use crate::dataset::{Dataset, Session};
use crate::error::DataError;
use crate::frame_source::{FrameSource, VideoFrames, VideoView};
use crate::options::OpenOptions;
use crate::readers::ending::{finish, no_sessions, Read, SceneFrom, SplitFrom};
use crate::readers::{fit_rig, keep_session, sorted_entries, Layout};
use crate::truth::GroundTruth;
use crate::video::{probe, FrameCache, VideoInfo, VideoStream};
use geometry::matv5::{self, MatFile};
use geometry::units::LengthUnit;
use geometry::Rig;
use pose::PoseSequence;
use rayon::prelude::*;
use regex::Regex;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

mod mocap;

use mocap::{frame_map, read_markers, struct_variable, Markers};

/// The paper's reconstruction cube for Rat7M: the arena, 1000 mm a side.
const ROOM_CUBE_MM: f64 = 1000.0;
/// The paper's frame gap for Rat7M: 80 frames of the 120 Hz videos.
const FRAME_GAP_S: f64 = 80.0 / 120.0;

static MAT_NAME: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r"^mocap-(s\d+)-(d\d+)\.mat$").expect("valid pattern"));
static VIDEO_NAME: LazyLock<Regex> = LazyLock::new(|| {
    Regex::new(r"(?i)^(s\d+)-(d\d+)-camera(\d+)-(\d+)\.mp4$").expect("valid pattern")
});
static CAMERA_NAME: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r"(?i)^camera(\d+)$").expect("valid pattern"));

/// `sX-dY` of a `mocap-sX-dY.mat` path.
pub(crate) fn session_of_mat(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_string_lossy().into_owned();
    let found = MAT_NAME.captures(&name)?;
    Some(format!("{}-{}", &found[1], &found[2]))
}

/// Session -> camera number -> chunks `(START, file)` in START order.
type VideoIndex = BTreeMap<String, BTreeMap<u32, Vec<(usize, PathBuf)>>>;

/// Opens the Rat7M recordings at `root`: one session per `mocap-sX-dY.mat` with videos.
pub(crate) fn open(root: &Path, options: &OpenOptions) -> Result<Dataset, DataError> {
    let mats: Vec<PathBuf> = sorted_entries(root, |p| p.is_file() && session_of_mat(p).is_some())?
        .into_iter()
        .map(|n| root.join(n))
        .collect();
    if mats.is_empty() {
        return Err(DataError::layout(root, "no mocap-sX-dY.mat file"));
    }
    let mut videos = VideoIndex::new();
    index_videos(root, 0, &mut videos)?;
    let cache = FrameCache::new(options.cache_bytes);
    let mut warnings = Vec::new();
    let mut sessions = Vec::with_capacity(mats.len());
    for mat in &mats {
        let name = session_of_mat(mat).unwrap_or_default();
        let session = match videos.remove(&name) {
            Some(cameras) => {
                open_session(mat, name.clone(), &cameras, options, &cache, &mut warnings)
            }
            None => Err(DataError::layout(
                mat,
                format!(
                    "no {name}-cameraN-START.mp4 videos under {}",
                    root.display()
                ),
            )),
        };
        keep_session(session, &name, options, &mut sessions, &mut warnings)?;
    }
    if sessions.is_empty() {
        return Err(no_sessions(root, &warnings));
    }
    for (name, cameras) in &videos {
        if let Some((_, chunks)) = cameras.iter().next() {
            warnings.push(format!(
                "{}: ignored, there is no mocap-{name}.mat",
                chunks[0].1.display()
            ));
        }
    }
    let test_subjects = options
        .test_subjects
        .clone()
        .unwrap_or_else(|| vec!["s5".into()]);
    finish(Read {
        root,
        layout: Layout::Rat7m,
        options,
        sessions,
        warnings,
        split: SplitFrom::Subjects {
            test_subjects: &test_subjects,
            subject_of: |name| name.split('-').next(),
        },
        scene: SceneFrom::Derived {
            overrides: None,
            units: Some(LengthUnit::Millimetre),
            fps: None,
            cube_side: Some(ROOM_CUBE_MM),
            frame_gap_s: Some(FRAME_GAP_S),
        },
    })
}

/// Finds `sX-dY-cameraN-START.mp4` files in `dir` and two levels of folders below it.
fn index_videos(dir: &Path, depth: usize, index: &mut VideoIndex) -> Result<(), DataError> {
    for name in sorted_entries(dir, |p| p.is_file())? {
        if let Some(found) = VIDEO_NAME.captures(&name) {
            let session = format!("{}-{}", &found[1], &found[2]).to_ascii_lowercase();
            let (Ok(camera), Ok(start)) = (found[3].parse::<u32>(), found[4].parse::<usize>())
            else {
                continue;
            };
            let chunks = index.entry(session).or_default().entry(camera).or_default();
            chunks.push((start, dir.join(&name)));
            chunks.sort();
        }
    }
    if depth < 2 {
        for name in sorted_entries(dir, |p| p.is_dir())? {
            if !name.starts_with('.') {
                index_videos(&dir.join(name), depth + 1, index)?;
            }
        }
    }
    Ok(())
}

/// Session `name` of the day `mat_path`, whose videos are `videos` (camera number -> chunks):
/// the day's cameras and their videos, the mocap markers, the samples kept (every
/// `rat7m_frame_step`-th one that every camera has a frame of), and the session of them.
fn open_session(
    mat_path: &Path,
    name: String,
    videos: &BTreeMap<u32, Vec<(usize, PathBuf)>>,
    options: &OpenOptions,
    cache: &FrameCache,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    let mat = matv5::read(mat_path).map_err(|e| DataError::calibration(mat_path, e.into()))?;
    let mocap = struct_variable(&mat, "mocap", mat_path)?;
    let DayCameras {
        rig,
        numbers,
        streams,
    } = read_cameras(&mat, mat_path, videos)?;
    let Markers {
        names: joint_names,
        positions: markers,
        samples,
    } = read_markers(mocap, mat_path)?;
    let cameras = struct_variable(&mat, "cameras", mat_path)?;
    let mut maps = Vec::with_capacity(rig.len());
    let mut chosen = Vec::with_capacity(rig.len());
    for (camera_name, number) in rig.names().iter().zip(&numbers) {
        let stream = streams.get(number).ok_or_else(|| {
            DataError::calibration_content(
                mat_path,
                format!("camera {camera_name} has no {name}-camera{number}-START.mp4 video"),
            )
        })?;
        maps.push(frame_map(cameras, camera_name, samples, mat_path)?);
        chosen.push(stream.clone());
    }
    let step = options.rat7m_frame_step.max(1);
    let kept = kept_samples(mat_path, &maps, &chosen, samples, step, warnings)?;
    let ground_truth = PoseSequence {
        frames: (0..kept.len()).collect(),
        positions: kept
            .iter()
            .flat_map(|&i| markers.iter().map(move |m| m[i]))
            .collect(),
        joint_names,
    };
    let sizes: Vec<[u32; 2]> = chosen.iter().map(VideoStream::size).collect();
    let rig = fit_rig(&rig, &sizes, options.size, mat_path)?;
    let views = chosen
        .into_iter()
        .zip(&maps)
        .map(|(stream, map)| VideoView {
            stream,
            frames: Some(kept.iter().filter_map(|&i| map[i]).collect()),
        })
        .collect();
    Ok(Session {
        name,
        frame_count: kept.len(),
        truth: GroundTruth::Loaded(ground_truth),
        rig,
        calibration: mat_path.to_path_buf(),
        track: None,
        source: FrameSource::Video(VideoFrames {
            views,
            size: options.size,
            cache: cache.clone(),
        }),
    })
}

/// The cameras of a recording day and their videos.
struct DayCameras {
    /// The cameras (`cameras` of the MAT file), sized like the first video.
    rig: Rig,
    /// The N of each camera's name `CameraN`, in rig order.
    numbers: Vec<u32>,
    /// Camera number -> its video chunks as one stream.
    streams: BTreeMap<u32, VideoStream>,
}

/// The day's cameras and videos; an error for a video of a camera the MAT file does not
/// have.
fn read_cameras(
    mat: &MatFile,
    mat_path: &Path,
    videos: &BTreeMap<u32, Vec<(usize, PathBuf)>>,
) -> Result<DayCameras, DataError> {
    let streams: BTreeMap<u32, VideoStream> = videos
        .iter()
        .map(|(&camera, chunks)| Ok((camera, chunk_stream(chunks)?)))
        .collect::<Result<_, DataError>>()?;
    let first_size = streams.values().next().map(VideoStream::size);
    let rig = geometry::calib::rat7m::from_mat(mat, mat_path, first_size)
        .map_err(|e| DataError::calibration(mat_path, e))?;
    let numbers: Vec<u32> = rig
        .names()
        .iter()
        .map(|n| {
            CAMERA_NAME
                .captures(n)
                .and_then(|c| c[1].parse().ok())
                .ok_or_else(|| {
                    DataError::calibration_content(
                        mat_path,
                        format!("camera {n} is not named CameraN"),
                    )
                })
        })
        .collect::<Result<_, _>>()?;
    for (camera, chunks) in videos {
        if !numbers.contains(camera) {
            return Err(DataError::layout(
                &chunks[0].1,
                format!(
                    "video of camera {camera}, which {} does not have",
                    mat_path.display()
                ),
            ));
        }
    }
    Ok(DayCameras {
        rig,
        numbers,
        streams,
    })
}

/// The mocap samples kept: every `step`-th one whose frame exists in the videos of every
/// camera (`maps`: per camera, the video frame of each sample; `streams`: its video); a
/// warning for those dropped, an error when none is left.
fn kept_samples(
    mat_path: &Path,
    maps: &[Vec<Option<usize>>],
    streams: &[VideoStream],
    samples: usize,
    step: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec<usize>, DataError> {
    let kept: Vec<usize> = (0..samples)
        .step_by(step)
        .filter(|&i| {
            maps.iter()
                .zip(streams)
                .all(|(map, s)| map[i].is_some_and(|f| f < s.frame_count()))
        })
        .collect();
    let expected = samples.div_ceil(step);
    if kept.len() < expected {
        warnings.push(format!(
            "{}: {} of {expected} mocap samples dropped: their `frame` is missing or beyond a camera's videos",
            mat_path.display(),
            expected - kept.len()
        ));
    }
    if kept.is_empty() {
        return Err(DataError::calibration_content(
            mat_path,
            "no mocap sample has a frame in every camera's videos",
        ));
    }
    Ok(kept)
}

/// A camera's chunks as one stream, checked to follow each other without gaps.
fn chunk_stream(chunks: &[(usize, PathBuf)]) -> Result<VideoStream, DataError> {
    let infos: Vec<VideoInfo> = chunks
        .par_iter()
        .map(|(_, path)| probe(path))
        .collect::<Result<_, _>>()?;
    let mut next = 0;
    for ((start, path), info) in chunks.iter().zip(&infos) {
        if *start != next {
            return Err(DataError::layout(
                path,
                format!(
                    "starts at frame {start}, but the camera's earlier chunks end at frame {next}"
                ),
            ));
        }
        next += info.frame_count();
    }
    VideoStream::from_chunks(infos)
}
