//! The fixed inputs that `examples/write_export_samples.rs` wrote once for the Python checks
//! (`tools/check_exports.py`, `tools/check_exports_moseq.py`), and the tests use again to
//! compare this writer's output with what pynwb, pandas and keypoint-MoSeq read then.
//! Shared through `#[path]` by the tests and the example; not every user uses every item.
#![allow(dead_code)]

use export::{NwbInput, Timing};
use geometry::nalgebra::{Matrix3, Vector3};
use geometry::{Camera, Distortion, Rig};
use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5::{Dataset, File, Group, IndexType, IterationOrder, LinkType, Location};
use pose::{Pose3d, PoseSequence};
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

/// Where the committed fixtures are.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A committed JSON fixture.
pub fn fixture(name: &str) -> Value {
    let path = fixtures().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

/// The fixed sample: 5 frames (numbers 10 to 15, 14 missing) of 3 keypoints, a missing
/// keypoint (NaN) in frame 12, awkward floats, two calibrated cameras (pinhole, fisheye).
pub struct Sample {
    /// Keypoints in millimetres.
    pub poses: PoseSequence,
    /// `[T * J]` confidences, NaN where the keypoint is missing.
    pub confidence: Vec<f64>,
    /// `[T * J]` cameras that saw each keypoint.
    pub ncams: Vec<u32>,
    /// Two cameras.
    pub rig: Rig,
    /// Skeleton edges.
    pub edges: Vec<[usize; 2]>,
    /// Learned weights of every learned edge (more than the skeleton's edges).
    pub weights: Vec<([usize; 2], f64)>,
    /// Timestamps for the variant with given times.
    pub timestamps: Vec<f64>,
}

/// The fixed sample.
pub fn sample() -> Sample {
    let nan = f64::NAN;
    let names = vec!["nose".into(), "ear_left".into(), "tail_base".into()];
    let frames = vec![10, 11, 12, 13, 15];
    let positions = vec![
        [12.5, -3.25, 101.0],
        [20.0, 4.5, 98.75],
        [-40.125, 0.0, 60.0],
        [12.75, -3.0, 100.5],
        [20.5, 4.0, 99.0],
        [-39.5, 0.5, 61.0],
        [13.0, -2.5, 100.0],
        [nan, nan, nan],
        [-39.0, 1.0, 62.0],
        [0.1 + 0.2, 1e-5, 1234.5678],
        [21.25, 3.5, -0.0],
        [-38.5, 1.5, 1e16],
        [14.0, -1.5, 99.5],
        [22.0, 3.0, 100.25],
        [-38.0, 2.0, 63.5],
    ];
    let confidence = vec![
        0.9, 0.8, 0.7, 0.95, 0.85, 0.75, 0.5, nan, 0.25, 1.0, 0.0, 0.125, 0.6, 0.3, 0.45,
    ];
    let ncams = confidence
        .iter()
        .map(|c: &f64| if c.is_nan() { 0 } else { 2 })
        .collect();
    let pinhole = Camera {
        name: "cam_1".into(),
        size: [640, 480],
        k: Matrix3::new(500.0, 0.0, 319.5, 0.0, 505.25, 239.5, 0.0, 0.0, 1.0),
        distortion: Distortion::Pinhole([-0.125, 0.0625, 0.001, -0.002, 0.0]),
        r: Matrix3::identity(),
        t: Vector3::new(0.0, 0.0, 400.0),
    };
    let fisheye = Camera {
        name: "cam_2".into(),
        size: [1280, 1024],
        k: Matrix3::new(800.0, 0.5, 640.0, 0.0, 800.0, 512.0, 0.0, 0.0, 1.0),
        distortion: Distortion::Fisheye([0.01, -0.02, 0.003, -0.0004]),
        r: Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        t: Vector3::new(10.0, -20.5, 350.0),
    };
    Sample {
        poses: PoseSequence::new(names, frames, positions).unwrap(),
        confidence,
        ncams,
        rig: Rig::new(vec![fisheye, pinhole]).unwrap(),
        edges: vec![[0, 1], [1, 2]],
        weights: vec![([0, 1], 0.93), ([1, 2], 0.41), ([0, 2], 0.05)],
        timestamps: vec![0.0, 0.04, 0.08, 0.125, 0.2],
    }
}

/// The full NWB input: fps 30 (a frame missing: timestamps), both cameras (linked through
/// the rig's device), edge weights, every field set.
pub fn full_input(sample: &Sample) -> NwbInput<'_> {
    let mut input = NwbInput::new(
        "sample session",
        "mouse-7",
        &sample.poses,
        &sample.confidence,
        Timing::Fps(30.0),
    );
    input.identifier = Some("bkind3d-export-sample".into());
    input.session_id = Some("sample-session".into());
    input.session_start_time = Some("2024-03-01T09:30:00.250+01:00".into());
    input.experimenter = vec!["Doe, Jane".into(), "Roe, Richard".into()];
    input.institution = Some("Example Institute".into());
    input.experiment_description = Some("Mice exploring an open field".into());
    input.keywords = vec!["behavior".into(), "3D pose".into()];
    input.lab = Some("Behaviour Lab".into());
    input.edge_rule = Some("the maximum spanning tree of the learned weights.".into());
    input.species = Some("Mus musculus".into());
    input.sex = Some("F".into());
    input.age = Some("P90D".into());
    input.subject_description = Some("C57BL/6J, from the breeder".into());
    input.unit = "mm".into();
    input.edges = &sample.edges;
    input.edge_weights = Some(&sample.weights);
    input.rig = Some(&sample.rig);
    input.software_version = "0.1.0".into();
    input
}

/// The sample's keypoints renumbered to consecutive frames 10 to 14.
pub fn regular_poses(sample: &Sample) -> PoseSequence {
    PoseSequence::new(
        sample.poses.joint_names.clone(),
        (10..15).collect(),
        sample.poses.positions.clone(),
    )
    .unwrap()
}

/// The variant with consecutive frames at 30 fps (`starting_time` and `rate`), both cameras,
/// no session start (the placeholder and its note), DANDI's subject fields given.
pub fn regular_input<'a>(sample: &'a Sample, poses: &'a PoseSequence) -> NwbInput<'a> {
    let mut input = NwbInput::new(
        "regular frames",
        "mouse-9",
        poses,
        &sample.confidence,
        Timing::Fps(30.0),
    );
    input.identifier = Some("mouse-9_regular".into());
    input.session_id = Some("regular".into());
    input.species = Some("Mus musculus".into());
    input.sex = Some("M".into());
    input.age = Some("P60D".into());
    input.edges = &sample.edges;
    input.rig = Some(&sample.rig);
    input.software_version = "0.1.0".into();
    input
}

/// The variant with given timestamps, one camera (linked as `device`), no weights, defaults
/// elsewhere.
pub fn one_camera_input<'a>(sample: &'a Sample, rig: &'a Rig) -> NwbInput<'a> {
    let mut input = NwbInput::new(
        "one camera",
        "rat-2",
        &sample.poses,
        &sample.confidence,
        Timing::Timestamps(&sample.timestamps),
    );
    input.identifier = Some("bkind3d-export-one-camera".into());
    input.session_start_time = Some("2024-03-01T08:00:00Z".into());
    input.edges = &sample.edges;
    input.rig = Some(rig);
    input.software_version = "0.1.0".into();
    input
}

/// The one-camera rig of [`one_camera_input`].
pub fn one_camera_rig(sample: &Sample) -> Rig {
    Rig::new(vec![sample.rig.cameras()[0].clone()]).unwrap()
}

/// 300 keypoints (more than uint8 edge indices hold), 2 frames, edges to the last one.
pub fn many_keypoints() -> (PoseSequence, Vec<f64>, Vec<[usize; 2]>) {
    let names = (0..300).map(|j| format!("kp{j:03}")).collect();
    let positions = (0..600).map(|i| [i as f64, 0.5, -1.0]).collect();
    let poses = PoseSequence::new(names, vec![0, 1], positions).unwrap();
    (poses, vec![0.5; 600], vec![[0, 299], [150, 299]])
}

/// The NWB input of [`many_keypoints`].
pub fn many_keypoints_input<'a>(
    poses: &'a PoseSequence,
    confidence: &'a [f64],
    edges: &'a [[usize; 2]],
) -> NwbInput<'a> {
    let mut input = NwbInput::new(
        "many keypoints",
        "mouse-8",
        poses,
        confidence,
        Timing::Fps(30.0),
    );
    input.identifier = Some("bkind3d-export-many-keypoints".into());
    input.session_start_time = Some("2024-03-01T08:00:00Z".into());
    input.edges = edges;
    input
}

/// The anipose pose-3d table of the sample (error unknown, as bkind3d writes it).
pub fn pose3d(sample: &Sample) -> Pose3d {
    Pose3d {
        poses: sample.poses.clone(),
        error: vec![f64::NAN; sample.confidence.len()],
        ncams: sample.ncams.clone(),
        score: sample.confidence.clone(),
    }
}

/// A float as JSON: NaN as null (JSON has no NaN), infinities as strings.
pub fn number(value: f64) -> Value {
    if value.is_nan() {
        Value::Null
    } else if value.is_infinite() {
        Value::String(if value > 0.0 { "inf" } else { "-inf" }.into())
    } else {
        json!(value)
    }
}

/// A JSON value back as a float (null: NaN).
pub fn float(value: &Value) -> f64 {
    match value {
        Value::Null => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        v => v.as_f64().unwrap_or_else(|| panic!("not a number: {v}")),
    }
}

/// Where two JSON values differ: floats equal to a few ulps (JSON parsing need not be
/// correctly rounded) with the sign of zero kept, null only equal to null; empty when equal.
pub fn differences(expected: &Value, got: &Value) -> Vec<String> {
    let mut found = Vec::new();
    compare(expected, got, "", &mut found);
    found
}

fn compare(expected: &Value, got: &Value, at: &str, found: &mut Vec<String>) {
    match (expected, got) {
        (Value::Object(a), Value::Object(b)) => {
            for key in a.keys().chain(b.keys().filter(|k| !a.contains_key(*k))) {
                match (a.get(key), b.get(key)) {
                    (Some(x), Some(y)) => compare(x, y, &format!("{at}/{key}"), found),
                    (x, _) => found.push(format!(
                        "{at}/{key}: only in the {}",
                        if x.is_some() { "expected" } else { "file" }
                    )),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                found.push(format!(
                    "{at}: {} items expected, {} found",
                    a.len(),
                    b.len()
                ));
            } else {
                for (i, (x, y)) in a.iter().zip(b).enumerate() {
                    compare(x, y, &format!("{at}[{i}]"), found);
                }
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let close = (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
            if !close || a.is_sign_negative() != b.is_sign_negative() {
                found.push(format!("{at}: expected {a:?}, found {b:?}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => found.push(format!("{at}: expected {a}, found {b}")),
    }
}

/// Panics listing the differences between `expected` and `got`.
pub fn assert_same(expected: &Value, got: &Value, what: &str) {
    let found = differences(expected, got);
    assert!(found.is_empty(), "{what}:\n{}", found.join("\n"));
}

/// `session_start_time` as Python's `datetime.isoformat()` writes it after pynwb read it:
/// microseconds in 6 digits, none when zero.
pub fn python_isoformat(text: &str) -> String {
    let (head, offset) = text.split_at(19);
    match offset.strip_prefix('.') {
        None => text.to_string(),
        Some(rest) => {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            let offset = &rest[digits.len()..];
            let micros = format!("{digits:0<6}");
            if micros == "000000" {
                format!("{head}{offset}")
            } else {
                format!("{head}.{micros}{offset}")
            }
        }
    }
}

/// What the NWB file of `input` should hold, in the JSON layout of
/// `tools/check_exports.py` (the values pynwb reads back), computed from the input.
pub fn expected_nwb(input: &NwbInput) -> Value {
    let poses = input.poses;
    let (frames, joints) = (poses.num_frames(), poses.num_joints());
    let consecutive = poses.frames.windows(2).all(|w| w[1] == w[0] + 1);
    let (timestamps, starting_time, rate) = match input.timing {
        Timing::Fps(fps) if consecutive => (
            Value::Null,
            number(poses.frames[0] as f64 / fps),
            number(fps),
        ),
        Timing::Fps(fps) => (
            json!(poses
                .frames
                .iter()
                .map(|&f| number(f as f64 / fps))
                .collect::<Vec<_>>()),
            Value::Null,
            Value::Null,
        ),
        Timing::Timestamps(times) => (
            json!(times.iter().map(|&t| number(t)).collect::<Vec<_>>()),
            Value::Null,
            Value::Null,
        ),
    };
    let start = export::normalize_rfc3339(
        input
            .session_start_time
            .as_deref()
            .unwrap_or(export::nwb::UNKNOWN_SESSION_START),
    )
    .unwrap();
    let notes = input
        .session_start_time
        .is_none()
        .then_some(export::nwb::UNKNOWN_SESSION_START_NOTE);
    let mut series = Map::new();
    for (j, name) in poses.joint_names.iter().enumerate() {
        let data: Vec<Value> = (0..frames)
            .map(|t| {
                let p = poses.positions[t * joints + j];
                json!([number(p[0]), number(p[1]), number(p[2])])
            })
            .collect();
        let confidence: Vec<Value> = (0..frames)
            .map(|t| number(input.confidence[t * joints + j]))
            .collect();
        series.insert(
            name.clone(),
            json!({
                "data": data,
                "unit": export::nwb::nwb_unit(&input.unit),
                "reference_frame": input.reference_frame,
                "confidence": confidence,
                "confidence_definition": input.confidence_definition,
                "timestamps": timestamps,
                "starting_time": starting_time,
                "rate": rate,
                "conversion": 1.0,
                "offset": 0.0,
                "resolution": -1.0,
                "comments": "no comments",
            }),
        );
    }
    let mut devices = Map::new();
    let cameras = input.rig.map(Rig::cameras).unwrap_or_default();
    for camera in cameras {
        let rows = |m: &Matrix3<f64>| -> Value {
            json!((0..3)
                .map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>())
                .collect::<Vec<_>>())
        };
        devices.insert(
            camera.name.clone(),
            json!({
                "neurodata_type": "CalibratedCamera",
                "description": export::nwb::camera_summary(camera, &export::nwb::nwb_unit(&input.unit)),
                "intrinsic_matrix": rows(&camera.k),
                "rotation_matrix": rows(&camera.r),
                "translation_vector": camera.t.as_slice(),
                "distortion_coefficients": camera.distortion.coefficients(),
            }),
        );
    }
    if cameras.len() > 1 {
        let names: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
        devices.insert(
            export::nwb::RIG_DEVICE.into(),
            json!({
                "neurodata_type": "Device",
                "description": export::nwb::rig_summary(&names),
            }),
        );
    }
    let device = match cameras {
        [] => Value::Null,
        [camera] => Value::from(camera.name.clone()),
        _ => Value::from(export::nwb::RIG_DEVICE),
    };
    json!({
        "identifier": input.identifier,
        "session_description": input.session_description,
        "session_id": input.session_id,
        "experimenter": input.experimenter,
        "institution": input.institution,
        "lab": input.lab,
        "experiment_description": input.experiment_description,
        "keywords": input.keywords,
        "notes": notes,
        "session_start_time": python_isoformat(&start),
        "timestamps_reference_time": python_isoformat(&start),
        "subject": {
            "subject_id": input.subject_id,
            "species": input.species,
            "sex": input.sex,
            "age": input.age,
            "age_reference": input.age.as_ref().map(|_| "birth"),
            "description": input.subject_description,
        },
        "devices": devices,
        "pose_estimation": {
            "description": export::nwb::description_of(input),
            "scorer": input.scorer,
            "source_software": "bkind3d",
            "source_software_version": input.software_version,
            "skeleton": "skeleton",
            "skeleton_subject": "subject",
            "device": device,
            "nodes": poses.joint_names,
            "edges": input.edges,
            "series_order": poses.joint_names,
            "series": series,
        },
    })
}

/// Reads an NWB file written by `export::write_nwb` with the hdf5 crate into the JSON layout
/// of [`expected_nwb`].
pub fn read_nwb(path: &Path) -> Value {
    let file = File::open(path).unwrap();
    let text = |group: &Group, name: &str| -> String { read_text(&group.dataset(name).unwrap()) };
    let behavior = file.group("processing/behavior").unwrap();
    let estimation = behavior.group("PoseEstimation").unwrap();
    let skeleton = behavior.group("Skeletons/skeleton").unwrap();
    let nodes: Vec<String> = skeleton
        .dataset("nodes")
        .unwrap()
        .read_raw::<VarLenUnicode>()
        .unwrap()
        .iter()
        .map(|s| s.as_str().to_string())
        .collect();
    let edges_dataset = skeleton.dataset("edges").unwrap();
    let edges: Vec<u64> = match edges_dataset.dtype().unwrap().to_descriptor().unwrap() {
        TypeDescriptor::Unsigned(_) => edges_dataset.read_raw::<u64>().unwrap(),
        other => panic!("edges are {other:?}, not unsigned"),
    };
    let edges: Vec<[u64; 2]> = edges.chunks(2).map(|p| [p[0], p[1]]).collect();
    let mut series = Map::new();
    let mut order = Vec::new();
    let names = estimation
        .member_names_by(IndexType::CreationOrder, IterationOrder::Increasing)
        .unwrap();
    for name in names {
        let Ok(group) = estimation.group(&name) else {
            continue;
        };
        if read_attr(&group, "neurodata_type") != "PoseEstimationSeries" {
            continue;
        }
        order.push(name.clone());
        let data = group.dataset("data").unwrap();
        assert_eq!(data.shape()[1], 3);
        let values = data.read_raw::<f64>().unwrap();
        let confidence = group.dataset("confidence").unwrap();
        let timestamps = group.dataset("timestamps").ok().map(|t| {
            json!(t
                .read_raw::<f64>()
                .unwrap()
                .into_iter()
                .map(number)
                .collect::<Vec<_>>())
        });
        let starting = group.dataset("starting_time").ok();
        let scalar = |d: &Dataset, name: &str| d.attr(name).unwrap().read_scalar::<f64>().unwrap();
        series.insert(
            name.clone(),
            json!({
                "data": values.chunks(3).map(|p| json!([number(p[0]), number(p[1]), number(p[2])])).collect::<Vec<_>>(),
                "unit": read_attr(&data, "unit"),
                "reference_frame": text(&group, "reference_frame"),
                "confidence": confidence.read_raw::<f64>().unwrap().into_iter().map(number).collect::<Vec<_>>(),
                "confidence_definition": read_attr(&confidence, "definition"),
                "timestamps": timestamps,
                "starting_time": starting.as_ref().map(|d| number(d.read_scalar::<f64>().unwrap())),
                "rate": starting.as_ref().map(|d| number(scalar(d, "rate"))),
                "conversion": scalar(&data, "conversion"),
                "offset": scalar(&data, "offset"),
                "resolution": scalar(&data, "resolution"),
                "comments": read_attr(&group, "comments"),
            }),
        );
    }
    let mut devices = Map::new();
    if let Ok(group) = file.group("general/devices") {
        for name in group.member_names().unwrap() {
            let camera = group.group(&name).unwrap();
            let matrix = |n: &str| -> Value {
                let v = camera.dataset(n).unwrap().read_raw::<f64>().unwrap();
                json!(v.chunks(3).map(|r| r.to_vec()).collect::<Vec<_>>())
            };
            let vector =
                |n: &str| -> Value { json!(camera.dataset(n).unwrap().read_raw::<f64>().unwrap()) };
            if read_attr(&camera, "neurodata_type") == "Device" {
                devices.insert(
                    name.clone(),
                    json!({
                        "neurodata_type": "Device",
                        "description": read_attr(&camera, "description"),
                    }),
                );
                continue;
            }
            devices.insert(
                name.clone(),
                json!({
                    "neurodata_type": read_attr(&camera, "neurodata_type"),
                    "description": read_attr(&camera, "description"),
                    "intrinsic_matrix": matrix("intrinsic_matrix"),
                    "rotation_matrix": matrix("rotation_matrix"),
                    "translation_vector": vector("translation_vector"),
                    "distortion_coefficients": vector("distortion_coefficients"),
                }),
            );
        }
    }
    let software = estimation.dataset("source_software").unwrap();
    let subject = file.group("general/subject").unwrap();
    let general = file.group("general").unwrap();
    let device = link_target(&file, &estimation, "device");
    json!({
        "identifier": text(&file, "identifier"),
        "session_description": text(&file, "session_description"),
        "session_id": general.dataset("session_id").ok().map(|d| read_text(&d)),
        "experimenter": general.dataset("experimenter").ok().map(|d| {
            d.read_raw::<VarLenUnicode>().unwrap().iter().map(|s| s.as_str().to_string()).collect::<Vec<_>>()
        }).unwrap_or_default(),
        "institution": general.dataset("institution").ok().map(|d| read_text(&d)),
        "lab": general.dataset("lab").ok().map(|d| read_text(&d)),
        "experiment_description": general.dataset("experiment_description").ok().map(|d| read_text(&d)),
        "keywords": general.dataset("keywords").ok().map(|d| {
            d.read_raw::<VarLenUnicode>().unwrap().iter().map(|s| s.as_str().to_string()).collect::<Vec<_>>()
        }).unwrap_or_default(),
        "notes": general.dataset("notes").ok().map(|d| read_text(&d)),
        "session_start_time": python_isoformat(&read_ascii(&file.dataset("session_start_time").unwrap())),
        "timestamps_reference_time": python_isoformat(&read_ascii(&file.dataset("timestamps_reference_time").unwrap())),
        "subject": {
            "subject_id": text(&subject, "subject_id"),
            "species": subject.dataset("species").ok().map(|d| read_text(&d)),
            "sex": subject.dataset("sex").ok().map(|d| read_text(&d)),
            "age": subject.dataset("age").ok().map(|d| read_text(&d)),
            "age_reference": subject.dataset("age").ok().map(|d| read_attr(&d, "reference")),
            "description": subject.dataset("description").ok().map(|d| read_text(&d)),
        },
        "devices": devices,
        "pose_estimation": {
            "description": text(&estimation, "description"),
            "scorer": text(&estimation, "scorer"),
            "source_software": read_text(&software),
            "source_software_version": read_attr(&software, "version"),
            "skeleton": link_target(&file, &estimation, "skeleton").map(|p| p.rsplit('/').next().unwrap().to_string()),
            "skeleton_subject": link_target(&file, &skeleton, "subject").map(|p| p.rsplit('/').next().unwrap().to_string()),
            "device": device.map(|p| p.rsplit('/').next().unwrap().to_string()),
            "nodes": nodes,
            "edges": edges,
            "series_order": order,
            "series": series,
        },
    })
}

/// The path (among the file's groups that a link may target) a soft link in `group`
/// resolves to; `None` when there is no such link.
fn link_target(file: &File, group: &Group, name: &str) -> Option<String> {
    if !group.link_exists(name) {
        return None;
    }
    let mut kind = None;
    group
        .iter_visit_default(|n, info| {
            if n == name {
                kind = Some(info.link_type);
            }
            Ok(())
        })
        .unwrap();
    assert!(
        matches!(kind, Some(LinkType::Soft)),
        "{name} is not a soft link"
    );
    let token = group.loc_info_by_name(name).unwrap().token;
    let candidates = [
        "general/subject".to_string(),
        "processing/behavior/Skeletons/skeleton".to_string(),
    ]
    .into_iter()
    .chain(
        file.group("general/devices")
            .map(|d| d.member_names().unwrap())
            .unwrap_or_default()
            .into_iter()
            .map(|n| format!("general/devices/{n}")),
    );
    for candidate in candidates {
        if file.loc_info_by_name(&candidate).unwrap().token == token {
            return Some(format!("/{candidate}"));
        }
    }
    panic!("link {name} points nowhere known")
}

/// A scalar UTF-8 text dataset.
pub fn read_text(dataset: &Dataset) -> String {
    dataset
        .read_scalar::<VarLenUnicode>()
        .unwrap()
        .as_str()
        .to_string()
}

/// A scalar ASCII text dataset.
pub fn read_ascii(dataset: &Dataset) -> String {
    dataset
        .read_scalar::<VarLenAscii>()
        .unwrap()
        .as_str()
        .to_string()
}

/// A scalar UTF-8 text attribute.
pub fn read_attr(location: &Location, name: &str) -> String {
    location
        .attr(name)
        .unwrap_or_else(|e| panic!("attribute {name}: {e}"))
        .read_scalar::<VarLenUnicode>()
        .unwrap()
        .as_str()
        .to_string()
}

/// Every object, link and attribute of an HDF5 file, one line each, sorted, in the form
/// `tools/check_exports.py` writes with h5py: `path group`, `path dataset <type> <shape>`,
/// `path -> target`, `path @name <type> <shape>`.
pub fn structure(path: &Path) -> Vec<String> {
    let file = File::open(path).unwrap();
    let mut lines = Vec::new();
    attributes(&file, "", &mut lines);
    walk(&file, &file, "", &mut lines);
    lines.sort();
    lines
}

fn walk(file: &File, group: &Group, prefix: &str, lines: &mut Vec<String>) {
    let mut links = Vec::new();
    group
        .iter_visit_default(|name, info| {
            links.push((name.to_string(), info.link_type));
            Ok(())
        })
        .unwrap();
    for (name, kind) in links {
        let path = format!("{prefix}/{name}");
        if matches!(kind, LinkType::Soft) {
            let token = group.loc_info_by_name(&name).unwrap().token;
            let target = find_token(file, "", token).expect("a dangling link");
            lines.push(format!("{path} -> {target}"));
            continue;
        }
        if let Ok(child) = group.group(&name) {
            lines.push(format!("{path} group"));
            attributes(&child, &path, lines);
            walk(file, &child, &path, lines);
        } else {
            let dataset = group.dataset(&name).unwrap();
            lines.push(format!(
                "{path} dataset {} {:?}",
                type_name(&dataset.dtype().unwrap().to_descriptor().unwrap()),
                dataset.shape()
            ));
            attributes(&dataset, &path, lines);
        }
    }
}

/// The hard-linked path of the object with `token`.
fn find_token(group: &Group, prefix: &str, token: hdf5::LocationToken) -> Option<String> {
    let mut links = Vec::new();
    group
        .iter_visit_default(|name, info| {
            links.push((name.to_string(), info.link_type));
            Ok(())
        })
        .unwrap();
    for (name, kind) in links {
        if !matches!(kind, LinkType::Hard) {
            continue;
        }
        let path = format!("{prefix}/{name}");
        if group.loc_info_by_name(&name).unwrap().token == token {
            return Some(path);
        }
        if let Ok(child) = group.group(&name) {
            if let Some(found) = find_token(&child, &path, token) {
                return Some(found);
            }
        }
    }
    None
}

fn attributes(location: &Location, path: &str, lines: &mut Vec<String>) {
    let at = if path.is_empty() { "/" } else { path };
    for name in location.attr_names().unwrap() {
        let attr = location.attr(&name).unwrap();
        let descriptor = attr.dtype().unwrap().to_descriptor().unwrap();
        lines.push(format!(
            "{at} @{name} {} {:?}",
            type_name(&descriptor),
            attr.shape()
        ));
    }
}

fn type_name(descriptor: &TypeDescriptor) -> String {
    use hdf5::types::{FloatSize, IntSize};
    let bits = |size: &IntSize| (*size as usize) * 8;
    match descriptor {
        TypeDescriptor::Float(FloatSize::U8) => "float64".into(),
        TypeDescriptor::Float(FloatSize::U4) => "float32".into(),
        TypeDescriptor::Integer(size) => format!("int{}", bits(size)),
        TypeDescriptor::Unsigned(size) => format!("uint{}", bits(size)),
        TypeDescriptor::VarLenUnicode => "utf8".into(),
        TypeDescriptor::VarLenAscii => "ascii".into(),
        TypeDescriptor::Reference(_) => "reference".into(),
        other => format!("{other:?}"),
    }
}
