//! NWB 2.x files holding bkind3d's 3D keypoints with the ndx-pose extension (0.4.0), readable
//! by pynwb (with or without ndx-pose installed: the specifications travel in the file) and by
//! keypoint-MoSeq's `load_keypoints(path, "nwb")`.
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
//!   general/subject                Subject: subject_id [, species, sex, age, description]
//!   general/devices/<camera>       CalibratedCamera (ndx-pose, a Device): description (the
//!                                  calibration in words), intrinsic_matrix, rotation_matrix,
//!                                  translation_vector, distortion_coefficients
//!   processing/behavior            ProcessingModule
//!     Skeletons/skeleton           Skeletons > Skeleton: nodes, edges (uint), link subject
//!     PoseEstimation               PoseEstimation: description, scorer,
//!                                  source_software (@version), link skeleton
//!                                  [, link device when the rig has exactly one camera]
//!       <keypoint>                 PoseEstimationSeries, one per keypoint (in the keypoints'
//!                                  order: the group tracks creation order): data (T, 3) float64
//!                                  @unit, reference_frame, confidence (T,) @definition,
//!                                  timestamps (T,) seconds (the first series holds them,
//!                                  the others link to them, as pynwb shares timestamps)
//!   specifications/{core,hdmf-common,hdmf-experimental,ndx-pose}/<version>/...
//! ```
//!
//! A PoseEstimation in ndx-pose 0.4.0 links at most one camera (`device`); its
//! MultiCameraPoseEstimation would hold one PoseEstimation per view, which keypoint-MoSeq
//! cannot read (it takes exactly one PoseEstimation per file) and which bkind3d has no 2D
//! estimates for. The fused 3D keypoints are therefore one PoseEstimation, the cameras are
//! CalibratedCamera devices in `/general/devices`, named in its description.
//!
//! NaN (missing) positions and confidences are stored as NaN. Learned edge weights have no
//! field in ndx-pose: they are listed in the PoseEstimation's description.

use crate::error::ExportError;
use crate::specs::SPECS;
pub use crate::specs::{NDX_POSE_VERSION, NWB_VERSION};
use crate::time::{normalize_rfc3339, now_rfc3339};
use crate::uuid::uuid4;
use geometry::{Camera, Distortion, Rig};
use hdf5::plist::group_create::LinkCreationOrder;
use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{File, Group, H5Type, Location, ObjectReference1};
use pose::PoseSequence;
use std::path::Path;

/// When the frames were taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Timing<'a> {
    /// A constant frame rate (frames per second): frame number `f` is at `f / fps` seconds
    /// after the session start.
    Fps(f64),
    /// One time per pose row, in seconds after the session start, strictly increasing.
    Timestamps(&'a [f64]),
}

/// Everything an NWB file of bkind3d's keypoints holds. [`NwbInput::new`] fills the optional
/// fields with defaults; set the public fields to change them.
#[derive(Clone, Debug)]
pub struct NwbInput<'a> {
    /// The file's `identifier`, unique to this file; `None`: a fresh random UUID.
    pub identifier: Option<String>,
    /// The `session_description`: the session's name or a sentence about it.
    pub session_description: String,
    /// `session_start_time` (and `timestamps_reference_time`) as RFC 3339 text with a UTC
    /// offset (`2024-03-01T09:30:00+01:00`, `...Z`); `None`: the file's creation time.
    pub session_start_time: Option<String>,
    /// The subject's `subject_id` (one subject per file, as ndx-pose and keypoint-MoSeq
    /// expect).
    pub subject_id: String,
    /// The subject's `species` (e.g. `Mus musculus`), if known.
    pub species: Option<String>,
    /// The subject's `sex` (`M`, `F`, `U` for unknown, `O` for other), if known. DANDI and
    /// nwbinspector ask for it.
    pub sex: Option<String>,
    /// The subject's `age` as an ISO 8601 duration (`P90D`), with respect to birth, if
    /// known. DANDI and nwbinspector ask for it (or a date of birth).
    pub age: Option<String>,
    /// The subject's `description`, if any.
    pub subject_description: Option<String>,
    /// The keypoints, in world units: one PoseEstimationSeries per joint, named after it.
    pub poses: &'a PoseSequence,
    /// Confidence of each position, `[T * J]` row-major like the positions (in [0, 1]; NaN
    /// where unknown).
    pub confidence: &'a [f64],
    /// How the confidence was computed (the `definition` of every `confidence` dataset).
    pub confidence_definition: String,
    /// The time of each pose row.
    pub timing: Timing<'a>,
    /// The positions' unit (`unit` of every `data`): NWB's names (`millimeters`,
    /// `centimeters`, `meters`, `micrometers`); `mm`, `cm`, `m`, `um` and the British
    /// spellings are written as those (see [`nwb_unit`]), anything else as given.
    pub unit: String,
    /// What the coordinates are relative to (every series' `reference_frame`).
    pub reference_frame: String,
    /// Skeleton edges as joint index pairs.
    pub edges: &'a [[usize; 2]],
    /// Learned edge weights, `[E]`, listed in the PoseEstimation's description.
    pub edge_weights: Option<&'a [f64]>,
    /// The calibrated cameras, written as CalibratedCamera devices.
    pub rig: Option<&'a Rig>,
    /// The PoseEstimation's `scorer`.
    pub scorer: String,
    /// The PoseEstimation's `description` (the cameras and edge weights are appended).
    pub description: String,
    /// The `version` of `source_software` ("bkind3d").
    pub software_version: String,
}

/// Default `confidence_definition`.
pub const CONFIDENCE_DEFINITION: &str = "Peak voxel probability of the keypoint's 3D heatmap \
    in bkind3d's volumetric bottleneck, in [0, 1]; NaN where unknown.";
/// Default `reference_frame`.
pub const REFERENCE_FRAME: &str = "The world frame of the camera calibration (OpenCV \
    convention: a camera maps a world point X to R X + t, see the CalibratedCamera devices in \
    /general/devices); origin and axes as calibrated.";
/// Default PoseEstimation `description`.
pub const DESCRIPTION: &str = "3D keypoints discovered by bkind3d (BKinD-3D, self-supervised \
    3D keypoint discovery from calibrated multi-view video), one PoseEstimationSeries per \
    keypoint, fused from all cameras in a 3D volume.";
/// The `source_software` of every file.
pub const SOURCE_SOFTWARE: &str = "bkind3d";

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

impl<'a> NwbInput<'a> {
    /// The input for `poses` with their `confidence` (`[T * J]`) and `timing`, of the session
    /// `session_description` and the subject `subject_id`; the rest defaults: a random
    /// identifier, the creation time as session start, unit `millimeters`,
    /// [`CONFIDENCE_DEFINITION`], [`REFERENCE_FRAME`], [`DESCRIPTION`], scorer `bkind3d`,
    /// this crate's version, no subject details, no edges, no cameras.
    pub fn new(
        session_description: &str,
        subject_id: &str,
        poses: &'a PoseSequence,
        confidence: &'a [f64],
        timing: Timing<'a>,
    ) -> NwbInput<'a> {
        NwbInput {
            identifier: None,
            session_description: session_description.into(),
            session_start_time: None,
            subject_id: subject_id.into(),
            species: None,
            sex: None,
            age: None,
            subject_description: None,
            poses,
            confidence,
            confidence_definition: CONFIDENCE_DEFINITION.into(),
            timing,
            unit: "millimeters".into(),
            reference_frame: REFERENCE_FRAME.into(),
            edges: &[],
            edge_weights: None,
            rig: None,
            scorer: SOURCE_SOFTWARE.into(),
            description: DESCRIPTION.into(),
            software_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// What the checks derive from the input.
struct Plan {
    identifier: String,
    unit: String,
    created: String,
    start: String,
    timestamps: Vec<f64>,
    description: String,
}

/// Writes `input` as an NWB file at `path` (atomically: to a temporary beside it, then
/// renamed into place; a failed write leaves nothing under `path` and keeps an older file).
///
/// Errors, before anything is written: an empty session description, subject id or unit; a
/// `session_start_time` that is not RFC 3339 with an offset; no frames; positions that do not
/// fill the frames; confidences or timestamps of the wrong length; a non-positive or
/// non-finite fps, or times that do not strictly increase (frame numbers with an fps); a
/// keypoint or camera name that HDF5 or ndx-pose cannot hold (empty, with `/`, `.`, `..`,
/// one of the PoseEstimation's own field names, or a duplicate); an edge that names a joint
/// out of range or joins a joint to itself; edge weights of another length than the edges;
/// text holding a NUL character.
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
    let plan = check(path, input)?;
    let temporary = files::temporary_path(path);
    let written = File::create(&temporary).and_then(|file| {
        write_file(&file, input, &plan)?;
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

/// The NWB name of a length unit: `mm` (or `millimetre(s)`, `millimeter`) is
/// `millimeters`, likewise `cm`, `m` and `um` / `µm`; anything else is kept as given.
/// nwbinspector accepts only NWB's names for a SpatialSeries.
///
/// ```
/// assert_eq!(export::nwb::nwb_unit("mm"), "millimeters");
/// assert_eq!(export::nwb::nwb_unit("metres"), "meters");
/// assert_eq!(export::nwb::nwb_unit("pixels"), "pixels");
/// ```
pub fn nwb_unit(unit: &str) -> String {
    match unit.trim().to_lowercase().as_str() {
        "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => "millimeters",
        "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => "centimeters",
        "m" | "metre" | "metres" | "meter" | "meters" => "meters",
        "um" | "µm" | "μm" | "micrometre" | "micrometres" | "micrometer" | "micrometers" => {
            "micrometers"
        }
        _ => return unit.to_string(),
    }
    .to_string()
}

/// Checks the input against what the format can hold; derives the times and texts.
fn check(path: &Path, input: &NwbInput) -> Result<Plan, ExportError> {
    let invalid = |problem: String| ExportError::invalid(path, problem);
    let poses = input.poses;
    let (frames, joints) = (poses.num_frames(), poses.num_joints());
    for (field, value) in [
        ("session description", &input.session_description),
        ("subject id", &input.subject_id),
        ("unit", &input.unit),
    ] {
        if value.trim().is_empty() {
            return Err(invalid(format!("the {field} is empty")));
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
    if let Some(identifier) = &input.identifier {
        if identifier.trim().is_empty() {
            return Err(invalid("the identifier is empty".into()));
        }
        texts.push(("identifier", identifier));
    }
    for (field, value) in [
        ("species", &input.species),
        ("sex", &input.sex),
        ("age", &input.age),
        ("subject description", &input.subject_description),
    ] {
        if let Some(value) = value {
            texts.push((field, value));
        }
    }
    if let Some((field, _)) = texts.iter().find(|(_, t)| t.contains('\0')) {
        return Err(invalid(format!("the {field} holds a NUL character")));
    }
    if frames == 0 {
        return Err(invalid(
            "no frames: an NWB time series needs at least one".into(),
        ));
    }
    if poses.positions.len() != frames * joints {
        return Err(invalid(format!(
            "{} positions do not fill {frames} frames of {joints} joints",
            poses.positions.len()
        )));
    }
    if input.confidence.len() != frames * joints {
        return Err(invalid(format!(
            "{} confidences for {frames} frames of {joints} joints (T * J = {})",
            input.confidence.len(),
            frames * joints
        )));
    }
    for (j, name) in poses.joint_names.iter().enumerate() {
        check_name(name, "keypoint").map_err(&invalid)?;
        if RESERVED.contains(&name.as_str()) {
            return Err(invalid(format!(
                "keypoint name {name:?} is a field of ndx-pose's PoseEstimation"
            )));
        }
        if poses.joint_names[..j].contains(name) {
            return Err(invalid(format!(
                "keypoint name {name:?} appears more than once"
            )));
        }
    }
    let timestamps: Vec<f64> = match input.timing {
        Timing::Fps(fps) => {
            if !(fps.is_finite() && fps > 0.0) {
                return Err(invalid(format!("fps {fps} is not a positive number")));
            }
            if let Some(w) = poses.frames.windows(2).find(|w| w[1] <= w[0]) {
                return Err(invalid(format!(
                    "frame numbers must increase: {} follows {}",
                    w[1], w[0]
                )));
            }
            poses.frames.iter().map(|&f| f as f64 / fps).collect()
        }
        Timing::Timestamps(times) => {
            if times.len() != frames {
                return Err(invalid(format!(
                    "{} timestamps for {frames} frames",
                    times.len()
                )));
            }
            if let Some(t) = times.iter().find(|t| !t.is_finite()) {
                return Err(invalid(format!("timestamp {t} is not a number of seconds")));
            }
            if let Some(w) = times.windows(2).find(|w| w[1] <= w[0]) {
                return Err(invalid(format!(
                    "timestamps must increase: {} follows {}",
                    w[1], w[0]
                )));
            }
            times.to_vec()
        }
    };
    for &[a, b] in input.edges {
        if a >= joints || b >= joints {
            return Err(invalid(format!(
                "edge [{a}, {b}] names a keypoint past the {joints} there are"
            )));
        }
        if a == b {
            return Err(invalid(format!(
                "edge [{a}, {b}] joins a keypoint to itself"
            )));
        }
    }
    if let Some(weights) = input.edge_weights {
        if weights.len() != input.edges.len() {
            return Err(invalid(format!(
                "{} edge weights for {} edges",
                weights.len(),
                input.edges.len()
            )));
        }
    }
    for camera in input.rig.map(Rig::cameras).unwrap_or_default() {
        check_name(&camera.name, "camera").map_err(&invalid)?;
    }
    let created = now_rfc3339();
    let start = match &input.session_start_time {
        None => created.clone(),
        Some(text) => normalize_rfc3339(text).ok_or_else(|| {
            invalid(format!(
                "session start time {text:?} is not an RFC 3339 date-time with a UTC offset \
                 (e.g. 2024-03-01T09:30:00+01:00)"
            ))
        })?,
    };
    let identifier = match &input.identifier {
        Some(identifier) => identifier.clone(),
        None => uuid4().map_err(|e| invalid(format!("no random identifier: {e}")))?,
    };
    Ok(Plan {
        identifier,
        unit: nwb_unit(&input.unit),
        created,
        start,
        timestamps,
        description: description_of(input),
    })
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

/// The PoseEstimation `description` written for `input`: the caller's description, then a
/// line naming the cameras, then one listing the learned edge weights (when given).
pub fn description_of(input: &NwbInput) -> String {
    let mut text = input.description.clone();
    if let Some(rig) = input.rig.filter(|r| !r.is_empty()) {
        text.push_str(&format!(
            "\nCameras: {} (CalibratedCamera devices in /general/devices{}).",
            rig.names().join(", "),
            if rig.len() == 1 {
                ", linked as `device`"
            } else {
                "; not linked as `device`: an ndx-pose PoseEstimation links one camera, \
                 these keypoints are fused from all of them"
            }
        ));
    }
    if let Some(weights) = input.edge_weights {
        let names = &input.poses.joint_names;
        let list: Vec<String> = input
            .edges
            .iter()
            .zip(weights)
            .map(|(&[a, b], w)| format!("{}-{}: {w}", names[a], names[b]))
            .collect();
        text.push_str(&format!(
            "\nLearned skeleton edge weights: {}.",
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(", ")
            }
        ));
    }
    text
}

/// Writes the whole layout into an open, empty file.
fn write_file(file: &File, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    let root: &Group = file;
    typed(root, "core", "NWBFile")?;
    text_attr(root, "nwb_version", NWB_VERSION)?;
    let created = ascii(&plan.created)?;
    root.new_dataset::<VarLenAscii>()
        .shape([1])
        .create("file_create_date")?
        .write_raw(&[created])?;
    text_dataset(root, "identifier", &plan.identifier)?;
    text_dataset(root, "session_description", &input.session_description)?;
    for name in ["session_start_time", "timestamps_reference_time"] {
        root.new_dataset::<VarLenAscii>()
            .shape(())
            .create(name)?
            .write_scalar(&ascii(&plan.start)?)?;
    }
    root.create_group("acquisition")?;
    root.create_group("analysis")?;
    let stimulus = root.create_group("stimulus")?;
    stimulus.create_group("presentation")?;
    stimulus.create_group("templates")?;

    let general = root.create_group("general")?;
    let subject = general.create_group("subject")?;
    typed(&subject, "core", "Subject")?;
    if let Some(age) = &input.age {
        let age = text_dataset(&subject, "age", age)?;
        text_attr(&age, "reference", "birth")?;
    }
    for (name, value) in [
        ("description", &input.subject_description),
        ("sex", &input.sex),
        ("species", &input.species),
    ] {
        if let Some(value) = value {
            text_dataset(&subject, name, value)?;
        }
    }
    text_dataset(&subject, "subject_id", &input.subject_id)?;
    let cameras = input.rig.map(Rig::cameras).unwrap_or_default();
    if !cameras.is_empty() {
        let devices = general.create_group("devices")?;
        for camera in cameras {
            write_camera(&devices, camera, &plan.unit)?;
        }
    }

    let behavior = root.create_group("processing")?.create_group("behavior")?;
    typed(&behavior, "core", "ProcessingModule")?;
    text_attr(
        &behavior,
        "description",
        "Behavioural data: 3D keypoints discovered by bkind3d",
    )?;
    let skeletons = behavior.create_group("Skeletons")?;
    typed(&skeletons, "ndx-pose", "Skeletons")?;
    let skeleton = skeletons.create_group("skeleton")?;
    typed(&skeleton, "ndx-pose", "Skeleton")?;
    write_skeleton(&skeleton, input)?;
    skeleton.link_soft("/general/subject", "subject")?;

    // Links kept in creation order, so that readers (h5py, pynwb) list the series in the
    // keypoints' order rather than by name.
    let estimation = behavior
        .create_group_builder()
        .with_create_plist(|p| p.link_creation_order(LinkCreationOrder::Indexed))
        .create("PoseEstimation")?;
    typed(&estimation, "ndx-pose", "PoseEstimation")?;
    text_dataset(&estimation, "description", &plan.description)?;
    text_dataset(&estimation, "scorer", &input.scorer)?;
    let software = text_dataset(&estimation, "source_software", SOURCE_SOFTWARE)?;
    text_attr(&software, "version", &input.software_version)?;
    estimation.link_soft("/processing/behavior/Skeletons/skeleton", "skeleton")?;
    if let [camera] = cameras {
        estimation.link_soft(&format!("/general/devices/{}", camera.name), "device")?;
    }
    write_series(&estimation, input, plan)?;

    let specifications = root.create_group("specifications")?;
    let mut version_group: Option<(&str, &str, Group)> = None;
    for spec in SPECS {
        let group = match &version_group {
            Some((namespace, version, group))
                if *namespace == spec.namespace && *version == spec.version =>
            {
                group.clone()
            }
            _ => {
                let namespace = match specifications.group(spec.namespace) {
                    Ok(group) => group,
                    Err(_) => specifications.create_group(spec.namespace)?,
                };
                let group = namespace.create_group(spec.version)?;
                version_group = Some((spec.namespace, spec.version, group.clone()));
                group
            }
        };
        text_dataset(&group, spec.name, spec.text)?;
    }
    let location = root.reference::<ObjectReference1>("specifications")?;
    root.new_attr::<ObjectReference1>()
        .shape(())
        .create(".specloc")?
        .write_scalar(&location)?;
    Ok(())
}

/// The skeleton's `nodes` (the keypoint names) and `edges` (index pairs, the narrowest
/// unsigned type that holds the indices: uint8 as the spec names it for up to 256 keypoints).
fn write_skeleton(skeleton: &Group, input: &NwbInput) -> hdf5::Result<()> {
    let names = &input.poses.joint_names;
    let nodes = names
        .iter()
        .map(|n| unicode(n))
        .collect::<hdf5::Result<Vec<_>>>()?;
    array(skeleton, "nodes", &[names.len()], &nodes)?;
    let flat: Vec<usize> = input.edges.iter().flatten().copied().collect();
    let shape = [input.edges.len(), 2];
    if names.len() <= 1 << 8 {
        let edges: Vec<u8> = flat.iter().map(|&i| i as u8).collect();
        array(skeleton, "edges", &shape, &edges)?;
    } else if names.len() <= 1 << 16 {
        let edges: Vec<u16> = flat.iter().map(|&i| i as u16).collect();
        array(skeleton, "edges", &shape, &edges)?;
    } else {
        let edges: Vec<u32> = flat.iter().map(|&i| i as u32).collect();
        array(skeleton, "edges", &shape, &edges)?;
    }
    Ok(())
}

/// One PoseEstimationSeries per keypoint.
fn write_series(estimation: &Group, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    let poses = input.poses;
    let (frames, joints) = (poses.num_frames(), poses.num_joints());
    let first = &poses.joint_names[0];
    let (first_frame, last_frame) = (poses.frames[0], poses.frames[frames - 1]);
    let timing = match input.timing {
        Timing::Fps(fps) => format!("frame number / {fps} fps"),
        Timing::Timestamps(_) => "as given".to_string(),
    };
    for (j, name) in poses.joint_names.iter().enumerate() {
        let series = estimation.create_group(name)?;
        typed(&series, "ndx-pose", "PoseEstimationSeries")?;
        text_attr(
            &series,
            "description",
            &format!(
                "3D position of keypoint {name} ({}), frames {first_frame} to {last_frame}; \
                 timestamps {timing}.",
                plan.unit
            ),
        )?;
        text_attr(&series, "comments", "no comments")?;
        let data: Vec<f64> = (0..frames)
            .flat_map(|t| poses.positions[t * joints + j])
            .collect();
        let data = array(&series, "data", &[frames, 3], &data)?;
        number_attr(&data, "conversion", 1.0)?;
        number_attr(&data, "offset", 0.0)?;
        number_attr(&data, "resolution", -1.0)?;
        text_attr(&data, "unit", &plan.unit)?;
        text_dataset(&series, "reference_frame", &input.reference_frame)?;
        let confidence: Vec<f64> = (0..frames)
            .map(|t| input.confidence[t * joints + j])
            .collect();
        let confidence = array(&series, "confidence", &[frames], &confidence)?;
        text_attr(&confidence, "definition", &input.confidence_definition)?;
        if j == 0 {
            let timestamps = array(&series, "timestamps", &[frames], &plan.timestamps)?;
            timestamps
                .new_attr::<i32>()
                .shape(())
                .create("interval")?
                .write_scalar(&1)?;
            text_attr(&timestamps, "unit", "seconds")?;
        } else {
            series.link_soft(
                &format!("/processing/behavior/PoseEstimation/{first}/timestamps"),
                "timestamps",
            )?;
        }
    }
    Ok(())
}

/// A camera as an ndx-pose CalibratedCamera, its calibration also in words.
fn write_camera(devices: &Group, camera: &Camera, unit: &str) -> hdf5::Result<()> {
    let group = devices.create_group(&camera.name)?;
    typed(&group, "ndx-pose", "CalibratedCamera")?;
    text_attr(&group, "description", &camera_summary(camera, unit))?;
    let rows = |m: &geometry::nalgebra::Matrix3<f64>| -> Vec<f64> {
        (0..3)
            .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
            .collect()
    };
    array(&group, "intrinsic_matrix", &[3, 3], &rows(&camera.k))?;
    array(&group, "rotation_matrix", &[3, 3], &rows(&camera.r))?;
    array(&group, "translation_vector", &[3], camera.t.as_slice())?;
    let coefficients = camera.distortion.coefficients();
    array(
        &group,
        "distortion_coefficients",
        &[coefficients.len()],
        &coefficients,
    )?;
    Ok(())
}

/// The calibration of `camera` in one paragraph (numbers with round-trip precision).
pub fn camera_summary(camera: &Camera, unit: &str) -> String {
    let list = |values: &[f64]| -> String {
        let items: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        format!("[{}]", items.join(", "))
    };
    let (model, names) = match camera.distortion {
        Distortion::Pinhole(_) => ("OpenCV pinhole", "k1, k2, p1, p2, k3"),
        Distortion::Fisheye(_) => ("OpenCV fisheye (cv::fisheye)", "k1, k2, k3, k4"),
    };
    let k = &camera.k;
    let rodrigues = geometry::rotation::matrix_to_rodrigues(&camera.r);
    let centre = camera.centre();
    format!(
        "Camera {} of the calibrated rig: image {} x {} px; {model} model, distortion \
         [{names}] = {}; intrinsics fx = {}, fy = {}, cx = {}, cy = {}, skew = {}; world -> \
         camera x_c = R X + t with R the Rodrigues rotation {} (radians) and t = {} {unit}; \
         camera centre in the world {} {unit}; pixel centres at integer coordinates.",
        camera.name,
        camera.size[0],
        camera.size[1],
        list(&camera.distortion.coefficients()),
        k[(0, 0)],
        k[(1, 1)],
        k[(0, 2)],
        k[(1, 2)],
        k[(0, 1)],
        list(rodrigues.as_slice()),
        list(camera.t.as_slice()),
        list(&[centre.x, centre.y, centre.z]),
    )
}

/// The `namespace`, `neurodata_type` and a fresh `object_id` of a typed NWB object.
fn typed(location: &Location, namespace: &str, neurodata_type: &str) -> hdf5::Result<()> {
    text_attr(location, "namespace", namespace)?;
    text_attr(location, "neurodata_type", neurodata_type)?;
    let id = uuid4().map_err(|e| hdf5::Error::from(format!("no random object_id: {e}")))?;
    text_attr(location, "object_id", &id)
}

/// UTF-8 variable-length text, as pynwb stores text.
fn unicode(text: &str) -> hdf5::Result<VarLenUnicode> {
    text.parse()
        .map_err(|e| hdf5::Error::from(format!("text {text:?}: {e}")))
}

/// ASCII variable-length text, as pynwb stores dates.
fn ascii(text: &str) -> hdf5::Result<VarLenAscii> {
    VarLenAscii::from_ascii(text).map_err(|e| hdf5::Error::from(format!("text {text:?}: {e}")))
}

/// A scalar text attribute.
fn text_attr(location: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    location
        .new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&unicode(value)?)
}

/// A scalar float64 attribute.
fn number_attr(location: &Location, name: &str, value: f64) -> hdf5::Result<()> {
    location
        .new_attr::<f64>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}

/// A scalar text dataset.
fn text_dataset(group: &Group, name: &str, value: &str) -> hdf5::Result<hdf5::Dataset> {
    let dataset = group
        .new_dataset::<VarLenUnicode>()
        .shape(())
        .create(name)?;
    dataset.write_scalar(&unicode(value)?)?;
    Ok(dataset)
}

/// A dataset of `shape` holding `data` (row-major).
fn array<T: H5Type>(
    group: &Group,
    name: &str,
    shape: &[usize],
    data: &[T],
) -> hdf5::Result<hdf5::Dataset> {
    let dataset = group.new_dataset::<T>().shape(shape).create(name)?;
    if !data.is_empty() {
        dataset.write_raw(data)?;
    }
    Ok(dataset)
}
