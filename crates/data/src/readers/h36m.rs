//! Human3.6M as h36m-fetch's `process_all.py` leaves it: `S<n>/<Action>-<k>/annot.h5` with
//! `pose/3d` (`[rows, 32, 3]`, mm, in the coordinates of the row's camera: the
//! `D3_Positions_mono` poses), `frame` (1-based frame numbers) and `camera` (camera id per
//! row); images `S<n>/<Action>-<k>/imageSequence/<camera id>/img_%06d.jpg` numbered by
//! `frame`; and the subject's cameras in `S<n>/calibration.toml` (anipose format, cameras
//! named by id, translation in mm). Session frame `t` is the `t`-th frame annotated in every
//! camera with an image in every camera. Ground truth: the 17 standard joints, taken to
//! world coordinates with the first camera's extrinsics.

use crate::dataset::{Dataset, Session};
use crate::error::DataError;
use crate::frame_source::FrameSource;
use crate::options::OpenOptions;
use crate::project::Split;
use crate::readers::scene_estimate::{self, SceneInputs};
use crate::readers::{
    dataset_rig, fit_rig, keep_session, no_sessions, sorted_entries, split_by_subject, Layout,
};
use geometry::nalgebra::Vector3;
use geometry::Rig;
use pose::PoseSequence;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Joints in h36m's 32-joint poses.
const ALL_JOINTS: usize = 32;
/// The 17 standard joints: (index among the 32, name).
const JOINTS: [(usize, &str); 17] = [
    (0, "Hip"),
    (1, "RHip"),
    (2, "RKnee"),
    (3, "RFoot"),
    (6, "LHip"),
    (7, "LKnee"),
    (8, "LFoot"),
    (12, "Spine"),
    (13, "Thorax"),
    (14, "Neck"),
    (15, "Head"),
    (17, "LShoulder"),
    (18, "LElbow"),
    (19, "LWrist"),
    (25, "RShoulder"),
    (26, "RElbow"),
    (27, "RWrist"),
];
/// Frame rate of the Human3.6M videos.
const FPS: f64 = 50.0;
/// Cameras placing one joint further apart than this (mm) suggest a unit mismatch.
const AGREEMENT_MM: f64 = 10.0;

/// `pose/3d`, `frame` and `camera` of an `annot.h5`.
struct Annotations {
    /// `[rows * 32 * 3]`, camera coordinates.
    poses: Vec<f64>,
    frames: Vec<i64>,
    cameras: Vec<i64>,
}

pub(crate) fn open(root: &Path, options: &OpenOptions) -> Result<Dataset, DataError> {
    let subjects = sorted_entries(root, |p| p.is_dir() && is_subject(p))?;
    let test_subjects = options
        .test_subjects
        .clone()
        .unwrap_or_else(|| vec!["S9".into(), "S11".into()]);
    let mut sessions = Vec::new();
    let mut warnings = Vec::new();
    for subject in &subjects {
        let dir = root.join(subject);
        let step = if test_subjects.contains(subject) {
            options.h36m_test_frame_step.max(1)
        } else {
            1
        };
        for action in sorted_entries(&dir, |p| p.join("annot.h5").is_file())? {
            let name = format!("{subject}/{action}");
            let session = open_session(&dir, &name, step, options, &mut warnings);
            keep_session(session, &name, options, &mut sessions, &mut warnings)?;
        }
    }
    if sessions.is_empty() {
        if warnings.is_empty() {
            return Err(DataError::layout(root, "no S<n>/<Action>/annot.h5 found"));
        }
        return Err(no_sessions(root, &warnings));
    }
    let (test, train) = split_by_subject(&sessions, &test_subjects, |n| n.split('/').next());
    let rig = dataset_rig(&sessions, &mut warnings);
    let scene = scene_estimate::derive(&SceneInputs {
        overrides: None,
        cube_side: options.cube_side,
        rig: &rig,
        fps: FPS,
        units: "mm",
        truths: sessions
            .iter()
            .filter_map(|s| s.ground_truth.as_ref())
            .collect(),
    });
    Ok(Dataset {
        root: root.to_path_buf(),
        layout: Layout::H36m,
        rig,
        sessions,
        split: Some(Split { train, test }),
        scene,
        warnings,
    })
}

fn is_subject(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix('S'))
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

fn open_session(
    subject_dir: &Path,
    name: &str,
    step: usize,
    options: &OpenOptions,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    let calibration = subject_dir.join("calibration.toml");
    let rig = geometry::calib::anipose::read(&calibration).map_err(|e| DataError::Calibration {
        path: calibration.clone(),
        message: e.to_string(),
    })?;
    let session_dir = subject_dir.join(name.rsplit('/').next().unwrap_or(name));
    let annot = session_dir.join("annot.h5");
    let annotations = read_annotations(&annot)?;
    let images = session_dir.join("imageSequence");
    for dir in sorted_entries(&images, |p| p.is_dir())? {
        if rig.get(&dir).is_none() {
            return Err(DataError::layout(
                images.join(&dir),
                format!(
                    "images of camera {dir}, which {} does not have",
                    calibration.display()
                ),
            ));
        }
    }
    let mut rows: Vec<BTreeMap<i64, usize>> = Vec::with_capacity(rig.len());
    for camera in rig.names() {
        let dir = images.join(camera);
        if !dir.is_dir() {
            return Err(DataError::Calibration {
                path: calibration.clone(),
                message: format!("camera {camera} has no images in {}", dir.display()),
            });
        }
        let by_frame: BTreeMap<i64, usize> = (0..annotations.frames.len())
            .filter(|&r| annotations.cameras[r].to_string() == camera)
            .map(|r| (annotations.frames[r], r))
            .collect();
        if by_frame.is_empty() {
            return Err(DataError::layout(
                &annot,
                format!("has no rows of camera {camera}"),
            ));
        }
        rows.push(by_frame);
    }
    let annotated: BTreeSet<i64> = rows[0]
        .keys()
        .filter(|f| rows.iter().all(|r| r.contains_key(f)))
        .copied()
        .collect();
    let path_of =
        |camera: &str, frame: i64| images.join(camera).join(format!("img_{frame:06}.jpg"));
    let complete: Vec<i64> = annotated
        .iter()
        .filter(|&&f| rig.names().iter().all(|c| path_of(c, f).is_file()))
        .copied()
        .collect();
    let dropped = rows.iter().map(BTreeMap::len).max().unwrap_or(0) - complete.len();
    if dropped > 0 {
        warnings.push(format!(
            "{}: {dropped} annotated frames left out, not annotated or without an image in every camera",
            annot.display()
        ));
    }
    let frames: Vec<i64> = complete.into_iter().step_by(step).collect();
    if frames.is_empty() {
        return Err(DataError::layout(
            &annot,
            "no frame is annotated and imaged in every camera",
        ));
    }
    let files: Vec<Vec<PathBuf>> = rig
        .names()
        .iter()
        .map(|c| frames.iter().map(|&f| path_of(c, f)).collect())
        .collect();
    let sizes = files
        .iter()
        .map(|view| {
            image::image_dimensions(&view[0])
                .map(|(w, h)| [w, h])
                .map_err(|e| DataError::Image {
                    path: view[0].clone(),
                    message: e.to_string(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let truth = world_truth(&annotations, &rig, &rows, &frames, &annot, warnings);
    let rig = fit_rig(&rig, &sizes, options.size, &calibration)?;
    Ok(Session {
        name: name.to_string(),
        frame_count: frames.len(),
        ground_truth: Some(truth),
        rig,
        source: FrameSource::ImageFolders {
            files,
            size: options.size,
        },
    })
}

/// Reads the datasets `pose/3d`, `frame` and `camera`, checking their shapes.
fn read_annotations(path: &Path) -> Result<Annotations, DataError> {
    let fail = |message: String| DataError::layout(path, message);
    let file = hdf5::File::open(path).map_err(|e| fail(format!("cannot read as HDF5: {e}")))?;
    let dataset = |key: &str| {
        file.dataset(key).map_err(|_| {
            fail(format!(
                "has no `{key}` dataset (h36m-fetch's annot.h5 has pose/3d, frame, camera; found {:?})",
                file.member_names().unwrap_or_default()
            ))
        })
    };
    let poses = dataset("pose/3d")?;
    let rows = poses.shape().first().copied().unwrap_or(0);
    if poses.shape().iter().product::<usize>() != rows * ALL_JOINTS * 3 || rows == 0 {
        return Err(fail(format!(
            "pose/3d has shape {:?}, expected [rows, 32, 3]",
            poses.shape()
        )));
    }
    let read_f64 =
        |d: hdf5::Dataset, key: &str| d.read_raw::<f64>().map_err(|e| fail(format!("{key}: {e}")));
    let read_i64 = |key: &str| {
        dataset(key)?
            .read_raw::<i64>()
            .map_err(|e| fail(format!("{key}: {e}")))
    };
    let annotations = Annotations {
        poses: read_f64(poses, "pose/3d")?,
        frames: read_i64("frame")?,
        cameras: read_i64("camera")?,
    };
    if annotations.frames.len() != rows || annotations.cameras.len() != rows {
        return Err(fail(format!(
            "pose/3d has {rows} rows, frame {} and camera {}",
            annotations.frames.len(),
            annotations.cameras.len()
        )));
    }
    Ok(annotations)
}

/// The 17 joints of every kept frame in world coordinates (via the first camera), with a
/// warning when the cameras disagree (calibration not in mm, or another subject's).
fn world_truth(
    annotations: &Annotations,
    rig: &Rig,
    rows: &[BTreeMap<i64, usize>],
    frames: &[i64],
    annot: &Path,
    warnings: &mut Vec<String>,
) -> PoseSequence {
    let world = |view: usize, row: usize, joint: usize| {
        let camera = &rig.cameras()[view];
        let at = (row * ALL_JOINTS + joint) * 3;
        let p = Vector3::from_column_slice(&annotations.poses[at..at + 3]);
        camera.r.transpose() * (p - camera.t)
    };
    let mut positions = Vec::with_capacity(frames.len() * JOINTS.len());
    let mut disagreement: f64 = 0.0;
    for &frame in frames {
        for &(joint, _) in &JOINTS {
            let reference = world(0, rows[0][&frame], joint);
            for (view, by_frame) in rows.iter().enumerate().skip(1) {
                disagreement =
                    disagreement.max((world(view, by_frame[&frame], joint) - reference).norm());
            }
            positions.push([reference.x, reference.y, reference.z]);
        }
    }
    if disagreement > AGREEMENT_MM {
        warnings.push(format!(
            "{}: pose/3d of different cameras lands up to {disagreement:.1} mm apart in world coordinates; is the subject's calibration.toml in mm?",
            annot.display()
        ));
    }
    PoseSequence {
        joint_names: JOINTS.iter().map(|(_, n)| n.to_string()).collect(),
        frames: (0..frames.len()).collect(),
        positions,
    }
}
