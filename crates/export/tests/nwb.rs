//! The NWB writer against what pynwb 4.2.0 / ndx-pose 0.4.0 read back from files it wrote
//! with the same inputs (tests/fixtures/nwb_checked.json, by tools/check_exports.py), and
//! its handling of bad input.

mod common;

use common::{assert_same, fixture, read_attr, read_text};
use export::{write_nwb, ExportError, NwbInput, Timing};
use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{File, ObjectReference1, ReferencedObject};
use pose::PoseSequence;
use std::path::Path;

/// Writes the fixture's inputs into a fresh folder; returns the folder and the two files.
fn write_samples(sample: &common::Sample, rig: &geometry::Rig) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    write_nwb(&dir.path().join("sample.nwb"), &common::full_input(sample)).unwrap();
    write_nwb(
        &dir.path().join("sample_one_camera.nwb"),
        &common::one_camera_input(sample, rig),
    )
    .unwrap();
    let regular = common::regular_poses(sample);
    write_nwb(
        &dir.path().join("sample_regular.nwb"),
        &common::regular_input(sample, &regular),
    )
    .unwrap();
    dir
}

#[test]
fn the_files_hold_what_pynwb_read_back_with_and_without_ndx_pose() {
    let checked = fixture("nwb_checked.json");
    let sample = common::sample();
    let rig = common::one_camera_rig(&sample);
    let dir = write_samples(&sample, &rig);
    let regular = common::regular_poses(&sample);
    for (name, input) in [
        ("sample.nwb", common::full_input(&sample)),
        (
            "sample_one_camera.nwb",
            common::one_camera_input(&sample, &rig),
        ),
        (
            "sample_regular.nwb",
            common::regular_input(&sample, &regular),
        ),
    ] {
        let file = &checked["files"][name];
        let pynwb = &file["read_with_ndx_pose"];
        // What pynwb read then is what this writer writes now ...
        assert_same(pynwb, &common::read_nwb(&dir.path().join(name)), name);
        // ... is what the inputs hold ...
        assert_same(&common::expected_nwb(&input), pynwb, name);
        // ... and reading without ndx-pose (types from the cached specifications) saw the
        // same, and the validator found nothing.
        assert_eq!(file["read_without_ndx_pose_equal"], true, "{name}");
        assert_eq!(file["checks_without_ndx_pose"]["ndx_pose_imported"], false);
        assert_eq!(
            file["validation"]["errors"],
            serde_json::json!([]),
            "{name}"
        );
        assert_eq!(file["validation"]["cli_returncode"], 0, "{name}");
        for flag in [
            "skeleton_is_linked_object",
            "skeleton_subject_is_file_subject",
            "object_ids_unique",
        ] {
            assert_eq!(file["checks_with_ndx_pose"][flag], true, "{name} {flag}");
        }
        assert_eq!(file["checks_with_ndx_pose"]["edges_dtype"], "uint8");
        // nwbinspector, with DANDI's configuration as with its own, found only what the
        // input left out.
        for config in ["nwbinspector", "nwbinspector_dandi"] {
            let mut found: Vec<&str> = file[config]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| f.as_str().unwrap().split(' ').nth(1).unwrap())
                .collect();
            found.sort();
            assert_eq!(found, left_out(&input), "{name} {config}");
        }
    }
    // nwbinspector, with DANDI's configuration as with its own, found nothing at all for the
    // file with every field given.
    assert_eq!(
        checked["files"]["sample.nwb"]["nwbinspector_dandi"],
        serde_json::json!([])
    );
    assert_eq!(checked["versions"]["pynwb"], "4.2.0");
    assert_eq!(checked["versions"]["hdmf"], "6.2.0");
    assert_eq!(checked["versions"]["ndx-pose"], "0.4.0");
}

/// The nwbinspector checks that report a field of `input` left out, sorted.
fn left_out(input: &NwbInput) -> Vec<&'static str> {
    let mut checks: Vec<&str> = [
        ("check_description", input.subject_description.is_none()),
        (
            "check_experiment_description",
            input.experiment_description.is_none(),
        ),
        ("check_experimenter_exists", input.experimenter.is_empty()),
        ("check_institution", input.institution.is_none()),
        ("check_keywords", input.keywords.is_empty()),
        ("check_subject_age", input.age.is_none()),
        ("check_subject_sex", input.sex.is_none()),
        ("check_subject_species_exists", input.species.is_none()),
    ]
    .into_iter()
    .filter(|(_, missing)| *missing)
    .map(|(check, _)| check)
    .collect();
    checks.sort();
    checks
}

#[test]
fn the_layout_is_the_one_pynwb_validated() {
    let checked = fixture("nwb_checked.json");
    let sample = common::sample();
    let rig = common::one_camera_rig(&sample);
    let dir = write_samples(&sample, &rig);
    for name in ["sample.nwb", "sample_one_camera.nwb", "sample_regular.nwb"] {
        let validated: Vec<String> = checked["files"][name]["structure"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect();
        let ours = common::structure(&dir.path().join(name));
        let missing: Vec<_> = validated.iter().filter(|l| !ours.contains(l)).collect();
        let extra: Vec<_> = ours.iter().filter(|l| !validated.contains(l)).collect();
        assert!(
            missing.is_empty() && extra.is_empty(),
            "{name}: missing {missing:#?}\nextra {extra:#?}"
        );
    }
}

#[test]
fn more_than_256_keypoints_get_wider_edge_indices() {
    let checked = fixture("nwb_checked.json");
    let many = &checked["many_keypoints"];
    assert_eq!(many["validation"]["errors"], serde_json::json!([]));
    assert_eq!(many["edges_dtype"], "uint16");
    let (poses, confidence, edges) = common::many_keypoints();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("many.nwb");
    write_nwb(
        &path,
        &common::many_keypoints_input(&poses, &confidence, &edges),
    )
    .unwrap();
    let file = File::open(&path).unwrap();
    let edges_dataset = file
        .dataset("processing/behavior/Skeletons/skeleton/edges")
        .unwrap();
    assert_eq!(
        edges_dataset.dtype().unwrap().to_descriptor().unwrap(),
        hdf5::types::TypeDescriptor::Unsigned(hdf5::types::IntSize::U2)
    );
    assert_eq!(edges_dataset.read_raw::<u16>().unwrap(), [0, 299, 150, 299]);
    assert_eq!(many["edges"], serde_json::json!(edges));
    assert_eq!(many["nodes"], 300);
}

#[test]
fn every_typed_object_has_its_own_uuid_and_the_root_its_version() {
    let sample = common::sample();
    let rig = common::one_camera_rig(&sample);
    let dir = write_samples(&sample, &rig);
    let path = dir.path().join("sample.nwb");
    let mut ids: Vec<String> = common::structure(&path)
        .iter()
        .filter(|l| l.contains(" @object_id "))
        .map(|l| {
            let at = l.split(" @object_id ").next().unwrap();
            let file = File::open(&path).unwrap();
            if at == "/" {
                read_attr(&file, "object_id")
            } else {
                read_attr(&file.group(at).unwrap(), "object_id")
            }
        })
        .collect();
    // NWBFile, Subject, 2 cameras, the rig's Device, ProcessingModule, Skeletons, Skeleton,
    // PoseEstimation, 3 PoseEstimationSeries.
    assert_eq!(ids.len(), 12);
    for id in &ids {
        let b = id.as_bytes();
        assert!(
            id.len() == 36 && b[8] == b'-' && b[14] == b'4' && b"89ab".contains(&b[19]),
            "{id}"
        );
    }
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 12, "object ids repeat");
    // A second file gets other ids.
    let again = dir.path().join("again.nwb");
    write_nwb(&again, &common::full_input(&sample)).unwrap();
    let first = read_attr(&File::open(&path).unwrap(), "object_id");
    let second = read_attr(&File::open(&again).unwrap(), "object_id");
    assert_ne!(first, second);

    let file = File::open(&path).unwrap();
    assert_eq!(read_attr(&file, "nwb_version"), export::nwb::NWB_VERSION);
    assert_eq!(read_attr(&file, "namespace"), "core");
    assert_eq!(read_attr(&file, "neurodata_type"), "NWBFile");
    let created = file
        .dataset("file_create_date")
        .unwrap()
        .read_raw::<VarLenAscii>()
        .unwrap();
    assert_eq!(created.len(), 1);
    assert!(export::normalize_rfc3339(created[0].as_str()).is_some());
}

#[test]
fn the_specifications_are_embedded_verbatim_and_located() {
    let sample = common::sample();
    let rig = common::one_camera_rig(&sample);
    let dir = write_samples(&sample, &rig);
    let file = File::open(dir.path().join("sample.nwb")).unwrap();
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let versions: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(specs.join("versions.json")).unwrap())
            .unwrap();
    let listed = versions["specifications"].as_array().unwrap();
    assert_eq!(listed.len(), 23);
    for entry in listed {
        let entry = entry.as_str().unwrap();
        let stored = read_text(&file.dataset(&format!("specifications/{entry}")).unwrap());
        let committed = std::fs::read_to_string(specs.join(format!("{entry}.json"))).unwrap();
        assert_eq!(stored, committed, "{entry}");
    }
    for namespace in ["core", "hdmf-common", "hdmf-experimental", "ndx-pose"] {
        assert!(file.group(&format!("specifications/{namespace}")).is_ok());
    }
    let location = file
        .attr(".specloc")
        .unwrap()
        .read_scalar::<ObjectReference1>()
        .unwrap();
    let ReferencedObject::Group(group) = file.dereference(&location).unwrap() else {
        panic!(".specloc does not reference a group");
    };
    assert_eq!(group.name(), "/specifications");
}

#[test]
fn missing_values_stay_nan_and_defaults_fill_the_rest() {
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("defaults.nwb");
    let input = NwbInput::new(
        "defaults",
        "m1",
        &sample.poses,
        &sample.confidence,
        Timing::Fps(25.0),
    );
    write_nwb(&path, &input).unwrap();
    let file = File::open(&path).unwrap();
    let series = file
        .group("processing/behavior/PoseEstimation/ear_left")
        .unwrap();
    let data = series.dataset("data").unwrap().read_raw::<f64>().unwrap();
    assert!(data[6..9].iter().all(|v| v.is_nan()), "{data:?}");
    assert_eq!(&data[..3], &[20.0, 4.5, 98.75]);
    let confidence = series
        .dataset("confidence")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert!(confidence[2].is_nan());
    let timestamps = series
        .dataset("timestamps")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert_eq!(timestamps, [0.4, 0.44, 0.48, 0.52, 0.6]);
    // An unknown session start is the fixed placeholder, said so in the notes, never the
    // time of writing; the identifier is a fresh UUID; no session id; no cameras, no
    // devices group; the crate's version; millimeters.
    let start = common::read_ascii(&file.dataset("session_start_time").unwrap());
    assert_eq!(start, export::nwb::UNKNOWN_SESSION_START);
    assert_eq!(
        read_text(&file.dataset("general/notes").unwrap()),
        export::nwb::UNKNOWN_SESSION_START_NOTE
    );
    assert!(file.dataset("general/session_id").is_err());
    assert!(file.dataset("general/experimenter").is_err());
    assert_eq!(
        common::read_ascii(&file.dataset("timestamps_reference_time").unwrap()),
        start
    );
    assert_eq!(read_text(&file.dataset("identifier").unwrap()).len(), 36);
    assert!(file.group("general/devices").is_err());
    let estimation = file.group("processing/behavior/PoseEstimation").unwrap();
    assert!(!estimation.link_exists("device"));
    let software = estimation.dataset("source_software").unwrap();
    assert_eq!(read_text(&software), "bkind3d");
    assert_eq!(read_attr(&software, "version"), env!("CARGO_PKG_VERSION"));
    assert_eq!(
        read_text(&estimation.dataset("description").unwrap()),
        export::nwb::DESCRIPTION
    );
    assert_eq!(
        read_attr(&series.dataset("data").unwrap(), "unit"),
        "millimeters"
    );
    assert!(file
        .group("general/subject")
        .unwrap()
        .dataset("species")
        .is_err());
    let nodes = file
        .dataset("processing/behavior/Skeletons/skeleton/nodes")
        .unwrap()
        .read_raw::<VarLenUnicode>()
        .unwrap();
    assert_eq!(nodes.len(), 3);
    let edges = file
        .dataset("processing/behavior/Skeletons/skeleton/edges")
        .unwrap();
    assert_eq!(edges.shape(), [0, 2]);
}

#[test]
fn the_description_names_the_cameras_and_lists_the_edge_weights() {
    let sample = common::sample();
    let input = common::full_input(&sample);
    let text = export::nwb::description_of(&input);
    assert!(text.starts_with(export::nwb::DESCRIPTION), "{text}");
    assert!(text.contains("Cameras: cam_1, cam_2"), "{text}");
    assert!(
        text.contains("linked as `device`")
            || text.contains("`device` links the Device camera_rig"),
        "{text}"
    );
    assert!(
        text.contains("\nSkeleton edges: the maximum spanning tree of the learned weights.\n"),
        "{text}"
    );
    assert!(
        text.ends_with(
            "Learned skeleton edge weights: nose-ear_left: 0.93, ear_left-tail_base: 0.41, \
             nose-tail_base: 0.05."
        ),
        "{text}"
    );
    let summary = export::nwb::camera_summary(&sample.rig.cameras()[1], "mm");
    assert!(
        summary.contains("OpenCV fisheye (cv::fisheye) model, distortion [k1, k2, k3, k4] = [0.01, -0.02, 0.003, -0.0004]"),
        "{summary}"
    );
    assert!(summary.contains("fx = 800, fy = 800, cx = 640, cy = 512, skew = 0.5"));
    assert!(summary.contains("t = [10, -20.5, 350] mm"));
}

/// Asserts that writing `input` fails with invalid input naming the file and mentioning
/// `needle`, and leaves the folder as it was (an older file intact, no temporary).
fn refused(input: &NwbInput, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.nwb");
    std::fs::write(&path, "older").unwrap();
    let error = write_nwb(&path, input).unwrap_err();
    assert!(matches!(error, ExportError::Invalid { .. }), "{error:?}");
    let message = error.to_string();
    assert!(message.contains("out.nwb"), "{message}");
    assert!(message.contains(needle), "{needle:?} not in {message:?}");
    assert_eq!(error.path(), path);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "older");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_input_is_refused_with_the_reason_and_writes_nothing() {
    let sample = common::sample();
    let base = || common::full_input(&sample);

    let short = &sample.confidence[..14];
    refused(
        &NwbInput {
            confidence: short,
            ..base()
        },
        "14 confidences for 5 frames of 3 joints",
    );
    refused(
        &NwbInput {
            timing: Timing::Fps(0.0),
            ..base()
        },
        "fps 0 is not a positive number",
    );
    refused(
        &NwbInput {
            timing: Timing::Fps(f64::NAN),
            ..base()
        },
        "fps NaN",
    );
    refused(
        &NwbInput {
            timing: Timing::Timestamps(&[0.0, 1.0]),
            ..base()
        },
        "2 timestamps for 5 frames",
    );
    refused(
        &NwbInput {
            timing: Timing::Timestamps(&[0.0, 1.0, 1.0, 2.0, 3.0]),
            ..base()
        },
        "timestamps must increase",
    );
    refused(
        &NwbInput {
            timing: Timing::Timestamps(&[0.0, 1.0, f64::INFINITY, 2.0, 3.0]),
            ..base()
        },
        "timestamp inf",
    );
    refused(
        &NwbInput {
            edges: &[[0, 3]],
            edge_weights: None,
            ..base()
        },
        "edge [0, 3]",
    );
    refused(
        &NwbInput {
            edges: &[[1, 1]],
            edge_weights: None,
            ..base()
        },
        "joins a keypoint to itself",
    );
    refused(
        &NwbInput {
            edge_weights: Some(&[([0, 5], 0.5)]),
            ..base()
        },
        "edge [0, 5] names a keypoint past the 3",
    );
    refused(
        &NwbInput {
            session_id: Some("S9/Walking-1".into()),
            ..base()
        },
        "the session id \"S9/Walking-1\" holds a `/`",
    );
    refused(
        &NwbInput {
            subject_id: "lab/mouse".into(),
            ..base()
        },
        "the subject id \"lab/mouse\" holds a `/`",
    );
    refused(
        &NwbInput {
            session_id: Some("".into()),
            ..base()
        },
        "the session id is empty",
    );
    refused(
        &NwbInput {
            experimenter: vec!["a\0b".into()],
            ..base()
        },
        "the experimenter holds a NUL character",
    );
    refused(
        &NwbInput {
            session_start_time: Some("2024-03-01 09:30".into()),
            ..base()
        },
        "is not an RFC 3339 date-time",
    );
    refused(
        &NwbInput {
            session_start_time: Some("2024-03-01T09:30:00".into()),
            ..base()
        },
        "with a UTC offset",
    );
    refused(
        &NwbInput {
            subject_id: " ".into(),
            ..base()
        },
        "the subject id is empty",
    );
    refused(
        &NwbInput {
            session_description: "".into(),
            ..base()
        },
        "session description is empty",
    );
    refused(
        &NwbInput {
            unit: "".into(),
            ..base()
        },
        "the unit is empty",
    );
    refused(
        &NwbInput {
            identifier: Some("".into()),
            ..base()
        },
        "the identifier is empty",
    );
    refused(
        &NwbInput {
            scorer: "a\0b".into(),
            ..base()
        },
        "the scorer holds a NUL character",
    );

    let renamed = |names: &[&str]| {
        let mut poses = sample.poses.clone();
        poses.joint_names = names.iter().map(|n| n.to_string()).collect();
        poses
    };
    let slash = renamed(&["nose", "ear/left", "tail"]);
    refused(
        &NwbInput {
            poses: &slash,
            ..base()
        },
        "keypoint name \"ear/left\" cannot name an HDF5 group",
    );
    let dot = renamed(&["nose", ".", "tail"]);
    refused(
        &NwbInput {
            poses: &dot,
            ..base()
        },
        "keypoint name \".\"",
    );
    let reserved = renamed(&["nose", "skeleton", "tail"]);
    refused(
        &NwbInput {
            poses: &reserved,
            ..base()
        },
        "is a field of ndx-pose's PoseEstimation",
    );
    let twice = renamed(&["nose", "tail", "nose"]);
    refused(
        &NwbInput {
            poses: &twice,
            ..base()
        },
        "\"nose\" appears more than once",
    );

    let backwards = PoseSequence::new(vec!["a".into()], vec![3, 1], vec![[0.0; 3]; 2]).unwrap();
    let confidence = [1.0, 1.0];
    refused(
        &NwbInput::new("s", "m", &backwards, &confidence, Timing::Fps(30.0)),
        "frame numbers must increase: 1 follows 3",
    );
    let empty = PoseSequence::new(vec!["a".into()], vec![], vec![]).unwrap();
    refused(
        &NwbInput::new("s", "m", &empty, &[], Timing::Fps(30.0)),
        "no frames",
    );
    let mut torn = sample.poses.clone();
    torn.positions.pop();
    refused(
        &NwbInput {
            poses: &torn,
            ..base()
        },
        "14 positions do not fill 5 frames of 3 joints",
    );

    let mut camera = sample.rig.cameras()[0].clone();
    camera.name = "left/top".into();
    let rig = geometry::Rig::new(vec![camera]).unwrap();
    refused(
        &NwbInput {
            rig: Some(&rig),
            ..base()
        },
        "camera name \"left/top\"",
    );
    let mut named_as_rig = sample.rig.cameras().to_vec();
    named_as_rig[0].name = export::nwb::RIG_DEVICE.into();
    let rig = geometry::Rig::new(named_as_rig).unwrap();
    refused(
        &NwbInput {
            rig: Some(&rig),
            ..base()
        },
        "camera name \"camera_rig\" is the name of the rig's own device",
    );
}

#[test]
fn regular_frames_are_stored_as_a_starting_time_and_a_rate() {
    let sample = common::sample();
    let regular = common::regular_poses(&sample);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("regular.nwb");
    write_nwb(&path, &common::regular_input(&sample, &regular)).unwrap();
    let file = File::open(&path).unwrap();
    let estimation = file.group("processing/behavior/PoseEstimation").unwrap();
    for name in &regular.joint_names {
        let series = estimation.group(name).unwrap();
        assert!(!series.link_exists("timestamps"), "{name}");
        let starting = series.dataset("starting_time").unwrap();
        assert_eq!(starting.read_scalar::<f64>().unwrap(), 10.0 / 30.0);
        let rate = starting.attr("rate").unwrap().read_scalar::<f64>().unwrap();
        assert_eq!(rate, 30.0);
        assert_eq!(read_attr(&starting, "unit"), "seconds");
    }
    // Several cameras: the PoseEstimation links the rig's Device, which names them.
    let device = file.group("general/devices/camera_rig").unwrap();
    assert_eq!(read_attr(&device, "neurodata_type"), "Device");
    assert!(read_attr(&device, "description").contains("cam_1, cam_2"));
    assert!(estimation.link_exists("device"));
}

#[test]
fn a_failed_write_leaves_nothing_and_a_good_one_no_temporary() {
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    // HDF5 cannot create the file: the error names the final path, nothing is left.
    let path = dir.path().join("missing").join("out.nwb");
    let error = write_nwb(&path, &common::full_input(&sample)).unwrap_err();
    assert!(matches!(error, ExportError::Hdf5 { .. }), "{error:?}");
    assert!(error.to_string().contains("out.nwb"), "{error}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // The temporary cannot be created (a folder is in its way): the old file stays.
    let path = dir.path().join("out.nwb");
    std::fs::write(&path, "older").unwrap();
    std::fs::create_dir(files::temporary_path(&path)).unwrap();
    assert!(write_nwb(&path, &common::full_input(&sample)).is_err());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "older");
    std::fs::remove_dir(files::temporary_path(&path)).unwrap();
    // A good write replaces the old file and leaves only it.
    write_nwb(&path, &common::full_input(&sample)).unwrap();
    assert!(File::open(&path).is_ok());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
