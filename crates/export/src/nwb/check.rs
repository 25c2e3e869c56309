//! The checks of an [`NwbInput`] against what NWB, ndx-pose and DANDI can hold, before
//! anything is written, and what they derive: the [`Plan`] of the file.

use super::describe::{description_of, nwb_unit, RIG_DEVICE};
use super::input::{NwbInput, Timing, UNKNOWN_SESSION_START, UNKNOWN_SESSION_START_NOTE};
use crate::error::ExportError;
use crate::time::{normalize_rfc3339, now_rfc3339};
use crate::uuid::uuid4;
use geometry::Rig;
use std::path::Path;

/// Names a PoseEstimation already uses for its own datasets and links (in ndx-pose 0.4.0 and
/// the files of earlier versions): keypoints cannot be named so.
const RESERVED: &[&str] = &[
    "description",
    "scorer",
    "source_software",
    "skeleton",
    "device",
    "devices",
    "original_videos",
    "labeled_videos",
    "dimensions",
    "source_video",
    "labeled_video",
    "nodes",
    "edges",
];

/// How the frames' times are stored.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Sampling {
    /// Consecutive frames at a constant rate: `starting_time` (seconds) and `rate` (Hz).
    Regular {
        /// Time of the first frame, seconds after the session start.
        start: f64,
        /// Frames per second.
        rate: f64,
    },
    /// One time per frame, seconds after the session start.
    Timestamps(Vec<f64>),
}

/// What the checks derive from the input.
pub(crate) struct Plan {
    pub identifier: String,
    pub unit: String,
    pub created: String,
    pub start: String,
    /// `/general/notes`, when the file needs one.
    pub notes: Option<&'static str>,
    pub sampling: Sampling,
    pub description: String,
}

/// Checks the input against what the format can hold; derives the times and texts.
pub(crate) fn check(path: &Path, input: &NwbInput) -> Result<Plan, ExportError> {
    let invalid = |problem: String| ExportError::invalid(path, problem);
    check_texts(input).map_err(&invalid)?;
    check_shapes(input).map_err(&invalid)?;
    let sampling = sampling(input).map_err(&invalid)?;
    let cameras = input.rig.map(Rig::cameras).unwrap_or_default();
    for camera in cameras {
        check_name(&camera.name, "camera").map_err(&invalid)?;
        if cameras.len() > 1 && camera.name == RIG_DEVICE {
            return Err(invalid(format!(
                "camera name {RIG_DEVICE:?} is the name of the rig's own device"
            )));
        }
    }
    let (start, notes) = match &input.session_start_time {
        None => (
            UNKNOWN_SESSION_START.to_string(),
            Some(UNKNOWN_SESSION_START_NOTE),
        ),
        Some(text) => (
            normalize_rfc3339(text).ok_or_else(|| {
                invalid(format!(
                    "session start time {text:?} is not an RFC 3339 date-time with a UTC \
                     offset (e.g. 2024-03-01T09:30:00+01:00)"
                ))
            })?,
            None,
        ),
    };
    let identifier = match &input.identifier {
        Some(identifier) => identifier.clone(),
        None => uuid4().map_err(|e| invalid(format!("no random identifier: {e}")))?,
    };
    Ok(Plan {
        identifier,
        unit: nwb_unit(&input.unit),
        created: now_rfc3339(),
        start,
        notes,
        sampling,
        description: description_of(input),
    })
}

/// Texts that must be given, texts HDF5 cannot hold (NUL), ids DANDI refuses (`/`).
fn check_texts(input: &NwbInput) -> Result<(), String> {
    for (field, value) in [
        ("session description", &input.session_description),
        ("subject id", &input.subject_id),
        ("unit", &input.unit),
    ] {
        if value.trim().is_empty() {
            return Err(format!("the {field} is empty"));
        }
    }
    let mut texts: Vec<(&str, &str)> = vec![
        ("session description", &input.session_description),
        ("subject id", &input.subject_id),
        ("confidence definition", &input.confidence_definition),
        ("unit", &input.unit),
        ("reference frame", &input.reference_frame),
        ("scorer", &input.scorer),
        ("description", &input.description),
        ("software version", &input.software_version),
    ];
    for (field, value) in [
        ("identifier", &input.identifier),
        ("session id", &input.session_id),
    ] {
        if let Some(value) = value {
            if value.trim().is_empty() {
                return Err(format!("the {field} is empty"));
            }
            texts.push((field, value));
        }
    }
    for (field, value) in [
        ("species", &input.species),
        ("sex", &input.sex),
        ("age", &input.age),
        ("subject description", &input.subject_description),
        ("experiment description", &input.experiment_description),
        ("institution", &input.institution),
        ("lab", &input.lab),
        ("edge rule", &input.edge_rule),
    ] {
        if let Some(value) = value {
            texts.push((field, value));
        }
    }
    texts.extend(
        input
            .experimenter
            .iter()
            .map(|e| ("experimenter", e.as_str())),
    );
    texts.extend(input.keywords.iter().map(|k| ("keyword", k.as_str())));
    if let Some((field, _)) = texts.iter().find(|(_, t)| t.contains('\0')) {
        return Err(format!("the {field} holds a NUL character"));
    }
    for (field, value) in [
        ("subject id", Some(&input.subject_id)),
        ("session id", input.session_id.as_ref()),
    ] {
        if value.is_some_and(|v| v.contains('/')) {
            return Err(format!(
                "the {field} {:?} holds a `/` (DANDI refuses it)",
                value.unwrap()
            ));
        }
    }
    Ok(())
}

/// Frames, positions, confidences, keypoint names and edges that fit together.
fn check_shapes(input: &NwbInput) -> Result<(), String> {
    let poses = input.poses;
    let (frames, joints) = (poses.num_frames(), poses.num_joints());
    if frames == 0 {
        return Err("no frames: an NWB time series needs at least one".into());
    }
    if poses.positions.len() != frames * joints {
        return Err(format!(
            "{} positions do not fill {frames} frames of {joints} joints",
            poses.positions.len()
        ));
    }
    if input.confidence.len() != frames * joints {
        return Err(format!(
            "{} confidences for {frames} frames of {joints} joints (T * J = {})",
            input.confidence.len(),
            frames * joints
        ));
    }
    for (j, name) in poses.joint_names.iter().enumerate() {
        check_name(name, "keypoint")?;
        if RESERVED.contains(&name.as_str()) {
            return Err(format!(
                "keypoint name {name:?} is a field of ndx-pose's PoseEstimation"
            ));
        }
        if poses.joint_names[..j].contains(name) {
            return Err(format!("keypoint name {name:?} appears more than once"));
        }
    }
    let weighted = input
        .edge_weights
        .unwrap_or_default()
        .iter()
        .map(|(e, _)| e);
    for &[a, b] in input.edges.iter().chain(weighted) {
        if a >= joints || b >= joints {
            return Err(format!(
                "edge [{a}, {b}] names a keypoint past the {joints} there are"
            ));
        }
        if a == b {
            return Err(format!("edge [{a}, {b}] joins a keypoint to itself"));
        }
    }
    Ok(())
}

/// The frames' times: regular sampling for consecutive frame numbers at an fps, else one
/// timestamp per frame; an error for a bad fps or times that do not strictly increase.
fn sampling(input: &NwbInput) -> Result<Sampling, String> {
    let poses = input.poses;
    match input.timing {
        Timing::Fps(fps) => {
            if !(fps.is_finite() && fps > 0.0) {
                return Err(format!("fps {fps} is not a positive number"));
            }
            if let Some(w) = poses.frames.windows(2).find(|w| w[1] <= w[0]) {
                return Err(format!(
                    "frame numbers must increase: {} follows {}",
                    w[1], w[0]
                ));
            }
            if poses.frames.windows(2).all(|w| w[1] == w[0] + 1) {
                Ok(Sampling::Regular {
                    start: poses.frames[0] as f64 / fps,
                    rate: fps,
                })
            } else {
                Ok(Sampling::Timestamps(
                    poses.frames.iter().map(|&f| f as f64 / fps).collect(),
                ))
            }
        }
        Timing::Timestamps(times) => {
            if times.len() != poses.num_frames() {
                return Err(format!(
                    "{} timestamps for {} frames",
                    times.len(),
                    poses.num_frames()
                ));
            }
            if let Some(t) = times.iter().find(|t| !t.is_finite()) {
                return Err(format!("timestamp {t} is not a number of seconds"));
            }
            if let Some(w) = times.windows(2).find(|w| w[1] <= w[0]) {
                return Err(format!(
                    "timestamps must increase: {} follows {}",
                    w[1], w[0]
                ));
            }
            Ok(Sampling::Timestamps(times.to_vec()))
        }
    }
}

/// A name HDF5 can hold as one path component.
fn check_name(name: &str, what: &str) -> Result<(), String> {
    if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\0']) {
        Err(format!(
            "{what} name {name:?} cannot name an HDF5 group (empty, `.`, `..`, or holding `/` \
             or NUL)"
        ))
    } else {
        Ok(())
    }
}
