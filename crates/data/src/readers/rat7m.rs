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
use crate::project::Split;
use crate::readers::scene_estimate::{self, SceneInputs};
use crate::readers::{
    dataset_rig, fit_rig, keep_session, no_sessions, sorted_entries, split_by_subject, Layout,
};
use crate::video::{probe, FrameCache, VideoInfo, VideoStream};
use geometry::matv5::{self, MatFile, StructArray, Value};
use pose::PoseSequence;
use rayon::prelude::*;
use regex::Regex;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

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
    let (test, train) = split_by_subject(&sessions, &test_subjects, |n| n.split('-').next());
    let rig = dataset_rig(&sessions, &mut warnings);
    let fps = match &sessions[0].source {
        FrameSource::Video(video) => video.views[0].stream.fps(),
        FrameSource::ImageFolders { .. } => 0.0,
    };
    let scene = scene_estimate::derive(&SceneInputs {
        overrides: None,
        cube_side: options.cube_side,
        rig: &rig,
        fps,
        units: "mm",
        truths: sessions
            .iter()
            .filter_map(|s| s.ground_truth.as_ref())
            .collect(),
    });
    Ok(Dataset {
        root: root.to_path_buf(),
        layout: Layout::Rat7m,
        rig,
        sessions,
        split: Some(Split { train, test }),
        scene,
        warnings,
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

fn open_session(
    mat_path: &Path,
    name: String,
    videos: &BTreeMap<u32, Vec<(usize, PathBuf)>>,
    options: &OpenOptions,
    cache: &FrameCache,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    let calib_error = |message: String| DataError::Calibration {
        path: mat_path.to_path_buf(),
        message,
    };
    let mat = matv5::read(mat_path).map_err(|e| calib_error(e.to_string()))?;
    let mocap = struct_variable(&mat, "mocap", mat_path)?;
    let streams: BTreeMap<u32, VideoStream> = videos
        .iter()
        .map(|(&camera, chunks)| Ok((camera, chunk_stream(chunks)?)))
        .collect::<Result<_, DataError>>()?;
    let first_size = streams.values().next().map(VideoStream::size);
    let rig = geometry::calib::rat7m::from_mat(&mat, mat_path, first_size)
        .map_err(|e| calib_error(e.to_string()))?;
    let numbers: Vec<u32> = rig
        .names()
        .iter()
        .map(|n| {
            CAMERA_NAME
                .captures(n)
                .and_then(|c| c[1].parse().ok())
                .ok_or_else(|| calib_error(format!("camera {n} is not named CameraN")))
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
    let (joint_names, markers, samples) = read_markers(mocap, mat_path)?;
    let cameras = struct_variable(&mat, "cameras", mat_path)?;
    let mut maps = Vec::with_capacity(rig.len());
    let mut chosen = Vec::with_capacity(rig.len());
    for (camera_name, number) in rig.names().iter().zip(&numbers) {
        let stream = streams.get(number).ok_or_else(|| {
            calib_error(format!(
                "camera {camera_name} has no {name}-camera{number}-START.mp4 video"
            ))
        })?;
        maps.push(frame_map(cameras, camera_name, samples, mat_path)?);
        chosen.push(stream.clone());
    }
    let step = options.rat7m_frame_step.max(1);
    let kept: Vec<usize> = (0..samples)
        .step_by(step)
        .filter(|&i| {
            maps.iter()
                .zip(&chosen)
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
        return Err(calib_error(
            "no mocap sample has a frame in every camera's videos".into(),
        ));
    }
    let joints = joint_names.len();
    let mut positions = Vec::with_capacity(kept.len() * joints);
    for &i in &kept {
        positions.extend(markers.iter().map(|m| m[i]));
    }
    let ground_truth = PoseSequence {
        joint_names,
        frames: (0..kept.len()).collect(),
        positions,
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
        ground_truth: Some(ground_truth),
        rig,
        source: FrameSource::Video(VideoFrames {
            views,
            size: options.size,
            cache: cache.clone(),
        }),
    })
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

/// The 1x1 struct variable `name`, or an error naming the file and what it holds.
fn struct_variable<'a>(
    mat: &'a MatFile,
    name: &str,
    path: &Path,
) -> Result<&'a StructArray, DataError> {
    match mat.get(name) {
        Some(Value::Struct(s)) if s.len() == 1 => Ok(s),
        other => Err(DataError::Calibration {
            path: path.to_path_buf(),
            message: format!(
                "expected a 1x1 struct `{name}`, found {} (variables: {:?})",
                other.map_or("nothing".into(), Value::describe),
                mat.names()
            ),
        }),
    }
}

/// Marker names (file order), positions `[marker][sample]` and the sample count.
#[allow(clippy::type_complexity)]
fn read_markers(
    mocap: &StructArray,
    path: &Path,
) -> Result<(Vec<String>, Vec<Vec<[f64; 3]>>, usize), DataError> {
    let mut samples = None;
    let mut markers = Vec::with_capacity(mocap.field_names.len());
    for name in &mocap.field_names {
        let bad = |problem: String| DataError::Calibration {
            path: path.to_path_buf(),
            message: format!("mocap.{name}: {problem}"),
        };
        let value = mocap.field(name).ok_or_else(|| bad("missing".into()))?;
        let numeric = value
            .as_numeric()
            .filter(|n| n.dims.len() == 2 && n.dims[1] == 3)
            .ok_or_else(|| {
                bad(format!(
                    "expected a [T, 3] array, found {}",
                    value.describe()
                ))
            })?;
        let t = numeric.dims[0];
        if *samples.get_or_insert(t) != t {
            return Err(bad(format!(
                "has {t} samples, other markers {}",
                samples.unwrap_or(0)
            )));
        }
        let column = |j: usize| &numeric.real[j * t..(j + 1) * t];
        let (x, y, z) = (column(0), column(1), column(2));
        markers.push((0..t).map(|i| [x[i], y[i], z[i]]).collect());
    }
    let samples = samples.ok_or_else(|| DataError::Calibration {
        path: path.to_path_buf(),
        message: "`mocap` has no markers".into(),
    })?;
    Ok((mocap.field_names.clone(), markers, samples))
}

/// `cameras.<camera>.frame`: the video frame of every mocap sample (`None` for NaN or
/// negative values).
fn frame_map(
    cameras: &StructArray,
    camera: &str,
    samples: usize,
    path: &Path,
) -> Result<Vec<Option<usize>>, DataError> {
    let bad = |problem: String| DataError::Calibration {
        path: path.to_path_buf(),
        message: format!("cameras.{camera}.frame: {problem}"),
    };
    let frame = cameras
        .field(camera)
        .and_then(Value::as_struct)
        .and_then(|s| s.field("frame"))
        .ok_or_else(|| bad("missing (the video frame of every mocap sample)".into()))?;
    let numeric = frame
        .as_numeric()
        .ok_or_else(|| bad(format!("expected numbers, found {}", frame.describe())))?;
    if numeric.len() != samples {
        return Err(bad(format!(
            "has {} entries, `mocap` has {samples} samples",
            numeric.len()
        )));
    }
    Ok(numeric
        .real
        .iter()
        .map(|&f| (f.is_finite() && f >= 0.0 && f.fract() == 0.0).then_some(f as usize))
        .collect())
}
