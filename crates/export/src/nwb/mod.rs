//! NWB 2.x files holding bkind3d's 3D keypoints with the ndx-pose extension (0.4.0), readable
//! by pynwb (with or without ndx-pose installed: the specifications travel in the file), by
//! keypoint-MoSeq's `load_keypoints(path, "nwb")` and movement's `load_poses.from_nwb_file`,
//! and holding what DANDI asks of a file where the caller gives it.
//!
//! The layout follows the one pynwb 4.2.0 with ndx-pose 0.4.0 writes for the same objects
//! (checked once with pynwb, its validator and nwbinspector by `tools/check_exports.py`,
//! pinned by `tests/fixtures/nwb_checked.json`):
//!
//! ```text
//! /                                NWBFile (core 2.11.0): nwb_version, object_id, .specloc
//!   identifier, session_description, session_start_time, timestamps_reference_time,
//!   file_create_date[1]
//!   acquisition/  analysis/  stimulus/{presentation,templates}/
//!   general/                       [session_id, experimenter[n], experiment_description,
//!                                  keywords[n], institution, lab, notes]
//!   general/subject                Subject: subject_id [, species, sex, age, description]
//!   general/devices/<camera>       CalibratedCamera (ndx-pose, a Device): description (the
//!                                  calibration in words), intrinsic_matrix, rotation_matrix,
//!                                  translation_vector, distortion_coefficients
//!   general/devices/camera_rig     Device standing for the rig (two cameras or more)
//!   processing/behavior            ProcessingModule
//!     Skeletons/skeleton           Skeletons > Skeleton: nodes, edges (uint), link subject
//!     PoseEstimation               PoseEstimation: description, scorer,
//!                                  source_software (@version), link skeleton,
//!                                  link device (the camera, or camera_rig)
//!       <keypoint>                 PoseEstimationSeries, one per keypoint (in the keypoints'
//!                                  order: the group tracks creation order): data (T, 3) float64
//!                                  @unit, reference_frame, confidence (T,) @definition, and
//!                                  starting_time @rate @unit for consecutive frames at an fps,
//!                                  else timestamps (T,) seconds (the first series holds them,
//!                                  the others link to them, as pynwb shares timestamps)
//!   specifications/{core,hdmf-common,hdmf-experimental,ndx-pose}/<version>/...
//! ```
//!
//! A PoseEstimation in ndx-pose 0.4.0 links one device; its MultiCameraPoseEstimation would
//! hold one PoseEstimation per view, which keypoint-MoSeq cannot read (it takes exactly one
//! PoseEstimation per file) and which bkind3d has no 2D estimates for. The fused 3D keypoints
//! are therefore one PoseEstimation linking a Device that stands for the rig; the cameras are
//! CalibratedCamera devices beside it, named in both descriptions.
//!
//! NaN (missing) positions and confidences are stored as NaN. Learned edge weights have no
//! field in ndx-pose: they are listed in the PoseEstimation's description.

mod check;
mod describe;
mod h5;
mod input;
mod layout;
mod pose;

pub use crate::specs::{NDX_POSE_VERSION, NWB_VERSION};
pub use describe::{camera_summary, description_of, nwb_unit, rig_summary, RIG_DEVICE};
pub use input::{
    NwbInput, Timing, CONFIDENCE_DEFINITION, DESCRIPTION, REFERENCE_FRAME, SOURCE_SOFTWARE,
    UNKNOWN_SESSION_START, UNKNOWN_SESSION_START_NOTE,
};

use crate::error::ExportError;
use hdf5::File;
use std::path::Path;

/// Writes `input` as an NWB file at `path` (atomically: to a temporary beside it, then
/// renamed into place; a failed write leaves nothing under `path` and keeps an older file).
///
/// Errors, before anything is written: an empty session description, subject id or unit (or
/// an identifier or session id given empty); a subject or session id holding `/`; a
/// `session_start_time` that is not RFC 3339 with an offset; no frames; positions that do not
/// fill the frames; confidences or timestamps of the wrong length; a non-positive or
/// non-finite fps, or times that do not strictly increase (frame numbers with an fps); a
/// keypoint or camera name that HDF5 or ndx-pose cannot hold (empty, with `/`, `.`, `..`,
/// one of the PoseEstimation's own field names, [`RIG_DEVICE`] among several cameras, or a
/// duplicate); an edge (or weighted edge) that names a joint out of range or joins a joint
/// to itself; text holding a NUL character.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("session.nwb");
/// let poses = pose::PoseSequence::new(vec!["nose".into(), "tail".into()], vec![0, 1],
///     vec![[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 8.0], [f64::NAN; 3]]).unwrap();
/// let confidence = [0.9, 0.8, 0.7, f64::NAN];
/// let mut input = export::NwbInput::new("session 1", "mouse-1", &poses, &confidence,
///     export::Timing::Fps(30.0));
/// input.edges = &[[0, 1]];
/// export::write_nwb(&path, &input).unwrap();
/// assert!(path.exists());
/// ```
pub fn write_nwb(path: &Path, input: &NwbInput) -> Result<(), ExportError> {
    let plan = check::check(path, input)?;
    let temporary = files::temporary_path(path);
    let written = File::create(&temporary).and_then(|file| {
        layout::write_file(&file, input, &plan)?;
        file.close()
    });
    if let Err(source) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(ExportError::Hdf5 {
            path: path.to_path_buf(),
            source,
        });
    }
    files::commit(&temporary, path)?;
    Ok(())
}
