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
use crate::readers::ending::{finish, Read, SceneFrom, SplitFrom};
use crate::readers::{fit_rig, keep_session, sorted_entries, Layout};
use crate::truth::GroundTruth;
use geometry::nalgebra::Vector3;
use geometry::units::LengthUnit;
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
/// The paper's reconstruction cube for Human3.6M: the capture room, 7500 mm a side.
const ROOM_CUBE_MM: f64 = 7500.0;
/// The paper's frame gap for Human3.6M: 20 frames at 50 Hz.
const FRAME_GAP_S: f64 = 20.0 / FPS;
/// Cameras placing one joint further apart than this (mm) suggest a unit mismatch.
const AGREEMENT_MM: f64 = 10.0;

/// `pose/3d`, `frame` and `camera` of an `annot.h5`.
struct Annotations {
    /// `[rows * 32 * 3]`, camera coordinates.
    poses: Vec<f64>,
    frames: Vec<i64>,
    cameras: Vec<i64>,
}

/// Opens the Human3.6M subjects at `root`: one session per `S<n>/<Action>/annot.h5`.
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
    if sessions.is_empty() && warnings.is_empty() {
        return Err(DataError::layout(root, "no S<n>/<Action>/annot.h5 found"));
    }
    finish(Read {
        root,
        layout: Layout::H36m,
        options,
        sessions,
        warnings,
        split: SplitFrom::Subjects {
            test_subjects: &test_subjects,
            subject_of: |name| name.split('/').next(),
        },
        scene: SceneFrom::Derived {
            overrides: None,
            units: Some(LengthUnit::Millimetre),
            fps: Some(FPS),
            cube_side: Some(ROOM_CUBE_MM),
            frame_gap_s: Some(FRAME_GAP_S),
        },
    })
}

/// True for a subject folder, `S<digits>`.
fn is_subject(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix('S'))
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Session `name` (`S<n>/<Action>`) of the subject folder `subject_dir`: the subject's
/// cameras, the annotations, the frames annotated and imaged in every camera (every
/// `step`-th one), their image files and sizes, and the ground truth in world coordinates.
fn open_session(
    subject_dir: &Path,
    name: &str,
    step: usize,
    options: &OpenOptions,
    warnings: &mut Vec<String>,
) -> Result<Session, DataError> {
    let calibration = subject_dir.join("calibration.toml");
    let rig = geometry::calib::anipose::read(&calibration)
        .map_err(|e| DataError::calibration(&calibration, e))?;
    let session_dir = subject_dir.join(name.rsplit('/').next().unwrap_or(name));
    let annot = session_dir.join("annot.h5");
    let annotations = read_annotations(&annot)?;
    let images = Images {
        dir: session_dir.join("imageSequence"),
    };
    images.check_cameras(&rig, &calibration)?;
    let rows = rows_by_camera(&annotations, &rig, &images, &calibration, &annot)?;
    let complete = complete_frames(&rows, &rig, &images, &annot, warnings);
    // Session frames are every `step`-th complete frame; every image recorded in every camera
    // (annotated or not) stays readable as the later frame of a training pair.
    let frames: Vec<i64> = complete.iter().step_by(step).copied().collect();
    let recorded = images.recorded(&rig)?;
    let selected: Vec<usize> = frames
        .iter()
        .filter_map(|&f| recorded.binary_search(&f).ok())
        .collect();
    if frames.is_empty() {
        return Err(DataError::layout(
            &annot,
            "no frame is annotated and imaged in every camera",
        ));
    }
    let files: Vec<Vec<PathBuf>> = rig
        .names()
        .iter()
        .map(|c| recorded.iter().map(|&f| images.frame(c, f)).collect())
        .collect();
    let sizes = files
        .iter()
        .map(|view| {
            let first = &view[selected[0]];
            image::image_dimensions(first)
                .map(|(w, h)| [w, h])
                .map_err(|e| DataError::image(first, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let truth = world_truth(&annotations, &rig, &rows, &frames, &annot, warnings);
    let rig = fit_rig(&rig, &sizes, options.size, &calibration)?;
    Ok(Session {
        name: name.to_string(),
        frame_count: frames.len(),
        truth: GroundTruth::Loaded(truth),
        rig,
        calibration,
        track: None,
        source: FrameSource::ImageFolders {
            files,
            numbers: Some(recorded.iter().map(|&f| f as usize).collect()),
            selected: Some(selected),
            size: options.size,
        },
    })
}

/// A session's `imageSequence` folder: `<camera id>/img_%06d.jpg` numbered by frame.
struct Images {
    dir: PathBuf,
}

impl Images {
    /// The image of `frame` of `camera`.
    fn frame(&self, camera: &str, frame: i64) -> PathBuf {
        self.dir.join(camera).join(format!("img_{frame:06}.jpg"))
    }

    /// Frame numbers (sorted) of the `img_NNNNNN.jpg` images every camera of `rig` has.
    fn recorded(&self, rig: &Rig) -> Result<Vec<i64>, DataError> {
        let mut common: Option<BTreeSet<i64>> = None;
        for camera in rig.names() {
            let names = sorted_entries(&self.dir.join(camera), |p| p.is_file())?;
            let numbers: BTreeSet<i64> = names
                .iter()
                .filter_map(|n| n.strip_prefix("img_")?.strip_suffix(".jpg")?.parse().ok())
                .collect();
            common = Some(match common {
                None => numbers,
                Some(known) => known.intersection(&numbers).copied().collect(),
            });
        }
        Ok(common.unwrap_or_default().into_iter().collect())
    }

    /// An error for images of a camera that the calibration does not have.
    fn check_cameras(&self, rig: &Rig, calibration: &Path) -> Result<(), DataError> {
        for dir in sorted_entries(&self.dir, |p| p.is_dir())? {
            if rig.get(&dir).is_none() {
                return Err(DataError::layout(
                    self.dir.join(&dir),
                    format!(
                        "images of camera {dir}, which {} does not have",
                        calibration.display()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Per camera of `rig`: annotated frame -> row of `annotations`; an error for a camera with
/// no image folder or no rows.
fn rows_by_camera(
    annotations: &Annotations,
    rig: &Rig,
    images: &Images,
    calibration: &Path,
    annot: &Path,
) -> Result<Vec<BTreeMap<i64, usize>>, DataError> {
    let mut rows = Vec::with_capacity(rig.len());
    for camera in rig.names() {
        let dir = images.dir.join(camera);
        if !dir.is_dir() {
            return Err(DataError::calibration_content(
                calibration,
                format!("camera {camera} has no images in {}", dir.display()),
            ));
        }
        let by_frame: BTreeMap<i64, usize> = (0..annotations.frames.len())
            .filter(|&r| annotations.cameras[r].to_string() == camera)
            .map(|r| (annotations.frames[r], r))
            .collect();
        if by_frame.is_empty() {
            return Err(DataError::layout(
                annot,
                format!("has no rows of camera {camera}"),
            ));
        }
        rows.push(by_frame);
    }
    Ok(rows)
}

/// The frames (numbers >= 0) annotated in every camera with an image in every camera, in
/// increasing order; a warning counting the annotated frames left out.
fn complete_frames(
    rows: &[BTreeMap<i64, usize>],
    rig: &Rig,
    images: &Images,
    annot: &Path,
    warnings: &mut Vec<String>,
) -> Vec<i64> {
    let complete: Vec<i64> = rows[0]
        .keys()
        .filter(|&&f| f >= 0 && rows.iter().all(|r| r.contains_key(&f)))
        .filter(|&&f| rig.names().iter().all(|c| images.frame(c, f).is_file()))
        .copied()
        .collect();
    let dropped = rows.iter().map(BTreeMap::len).max().unwrap_or(0) - complete.len();
    if dropped > 0 {
        warnings.push(format!(
            "{}: {dropped} annotated frames left out, not annotated or without an image in every camera",
            annot.display()
        ));
    }
    complete
}

/// Reads the datasets `pose/3d`, `frame` and `camera`, checking their shapes.
fn read_annotations(path: &Path) -> Result<Annotations, DataError> {
    let fail = |message: String| DataError::layout(path, message);
    let hdf5_error = |what: &str, source| DataError::Hdf5 {
        path: path.to_path_buf(),
        what: what.to_string(),
        source,
    };
    let file = hdf5::File::open(path).map_err(|e| hdf5_error("cannot read as HDF5", e))?;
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
        |d: hdf5::Dataset, key: &str| d.read_raw::<f64>().map_err(|e| hdf5_error(key, e));
    let read_i64 = |key: &str| {
        dataset(key)?
            .read_raw::<i64>()
            .map_err(|e| hdf5_error(key, e))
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
