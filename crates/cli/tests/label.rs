//! What users do with the output, through the binary on a tiny trained run: `predict
//! --format anipose,npz,nwb,dlc3d` writes every file and each holds the predicted values
//! (the DeepLabCut-3D CSV read back as pandas reads its three header rows; the NWB file's
//! float64 datasets found byte for byte, as HDF5 stores contiguous datasets: the structure of
//! the file itself is pinned against pynwb by the export crate's tests), and `label` writes
//! the labelled videos, refusing bad input with errors that name it.

mod common;

use common::{fail, succeed};
use data::video::probe;
use std::path::Path;

fn synth(dir: &Path, frames: &str, out: &str) {
    succeed(
        &[
            "synth",
            "--sessions",
            "2",
            "--frames",
            frames,
            "--cameras",
            "3",
            "--size",
            "64x64",
            "--arena",
            "500",
            "--output",
            "png",
            "--clean",
            "--out",
            out,
        ],
        dir,
    );
}

/// Little-endian bytes of `values`, as HDF5 stores a contiguous float64 dataset.
fn bytes(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
    values.into_iter().flat_map(f64::to_le_bytes).collect()
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn predict_writes_every_format_and_label_draws_the_videos() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    synth(root, "12", "synth");
    succeed(
        &[
            "train", "--data", "synth", "--preset", "smoke", "--device", "cpu", "--out", "run",
        ],
        root,
    );
    let message = fail(
        &["predict", "--run", "run", "--format", "anipose,parquet"],
        root,
    );
    assert!(
        message.contains("parquet") && message.contains("dlc3d"),
        "{message}"
    );
    let message = fail(&["predict", "--run", "run", "--sex", "female"], root);
    assert!(
        message.contains("--sex") && message.contains("\"female\"") && message.contains("M, F"),
        "{message}"
    );
    // The NWB files' metadata: the dataset's metadata.toml, under predict's options.
    std::fs::write(
        root.join("synth/metadata.toml"),
        "institution = \"Example Institute\"\n[subject]\nspecies = \"Rattus norvegicus\"\n\
         [sessions.s01-d1]\nstart_time = \"2024-03-01T09:30:00+01:00\"\n",
    )
    .unwrap();
    succeed(
        &[
            "predict",
            "--run",
            "run",
            "--device",
            "cpu",
            "--format",
            "anipose,npz,nwb,dlc3d",
            "--species",
            "Mus musculus",
            "--age",
            "P90D",
            "--experimenter",
            "Doe, Jane",
        ],
        root,
    );
    let predictions = root.join("run/predictions");
    let manifest = std::fs::read_to_string(predictions.join("manifest.toml")).unwrap();
    for format in ["anipose", "npz", "nwb", "dlc3d"] {
        assert!(manifest.contains(&format!("\"{format}\"")), "{manifest}");
    }
    let dataset = data::Dataset::open(&root.join("synth")).unwrap();
    let fps = dataset.scene.fps;
    for session in &dataset.sessions {
        let name = &session.name;
        let (archive, confidence) =
            pose::npz::read_scored_keypoint_archive(&predictions.join(format!("{name}.npz")))
                .unwrap();
        let confidence = confidence.expect("the npz holds the confidence");
        let poses = &archive.keypoints;
        let (t, j) = (poses.num_frames(), poses.num_joints());
        assert_eq!(t, 12);
        let table = pose::read_pose3d_csv(&predictions.join(format!("{name}.csv"))).unwrap();
        assert_eq!(
            table.poses, *poses,
            "{name}: CSV and npz hold the same keypoints"
        );
        assert_eq!(table.score, confidence, "{name}: score is the confidence");

        // DeepLabCut-3D, beside the predictions folder (keypoint-MoSeq's anipose loader reads
        // every CSV below the folder): scorer / bodyparts / coords header rows, the frame as
        // index column.
        let dlc_folder = root.join("run/predictions-dlc3d");
        assert!(!predictions.join("dlc3d").exists());
        let dlc = std::fs::read_to_string(dlc_folder.join(format!("{name}.csv"))).unwrap();
        let rows: Vec<Vec<&str>> = dlc.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 3 + t);
        assert_eq!(rows[0][0], "scorer");
        assert!(rows[0][1..].iter().all(|c| *c == "bkind3d"));
        assert_eq!(rows[1][0], "bodyparts");
        assert_eq!(rows[2][0], "coords");
        for k in 0..j {
            for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                assert_eq!(rows[1][1 + 3 * k + c], poses.joint_names[k]);
                assert_eq!(rows[2][1 + 3 * k + c], *axis);
            }
        }
        for (row, cells) in rows[3..].iter().enumerate() {
            assert_eq!(cells[0], poses.frames[row].to_string());
            let values: Vec<f64> = cells[1..].iter().map(|c| c.parse().unwrap()).collect();
            assert_eq!(values, poses.pose(row).as_flattened(), "{name} row {row}");
        }

        // NWB: an HDF5 file whose datasets hold the keypoints, confidence and timestamps.
        let nwb = std::fs::read(predictions.join(format!("{name}.nwb"))).unwrap();
        assert!(nwb.starts_with(b"\x89HDF\r\n\x1a\n"), "{name}.nwb is HDF5");
        for k in 0..j {
            let data = bytes((0..t).flat_map(|r| poses.pose(r)[k]));
            assert!(
                contains(&nwb, &data),
                "{name}.nwb: keypoint {k}'s (T, 3) data"
            );
            let scores = bytes((0..t).map(|r| confidence[r * j + k]));
            assert!(
                contains(&nwb, &scores),
                "{name}.nwb: keypoint {k}'s confidence"
            );
        }
        // Consecutive frames: NWB's regular sampling, a starting_time and the scene's rate.
        assert!(
            contains(&nwb, b"starting_time") && contains(&nwb, &bytes([fps])),
            "{name}.nwb: starting_time at {fps} fps"
        );
        for text in [
            "millimeters",
            "cam_1",
            "cam_3",
            "kp00",
            "bkind3d",
            "ndx-pose",
            "Mus musculus",
            "P90D",
            "Doe, Jane",
            "Example Institute",
        ] {
            assert!(contains(&nwb, text.as_bytes()), "{name}.nwb lacks {text:?}");
        }
        assert!(
            !contains(&nwb, b"Rattus"),
            "{name}.nwb: --species over metadata.toml"
        );
        let start = "2024-03-01T09:30:00+01:00";
        assert_eq!(
            contains(&nwb, start.as_bytes()),
            name == "s01-d1",
            "{name}.nwb"
        );
    }

    // Labelled videos of one session, two cameras and the 3D view.
    let first = dataset.sessions[0].name.clone();
    let listed = succeed(
        &[
            "label",
            "--run",
            "run",
            "--session",
            &first,
            "--cameras",
            "cam_1,cam_3",
            "--skeleton-3d",
        ],
        root,
    );
    let labelled = root.join("run/videos-labeled").join(&first);
    for file in ["cam_1.mp4", "cam_3.mp4", "skeleton-3d.mp4"] {
        let path = labelled.join(file);
        assert!(listed.contains(file), "{listed}");
        let info = probe(&path).unwrap();
        assert_eq!(info.frame_count(), 12, "{file}: every frame");
    }
    assert_eq!(probe(&labelled.join("cam_1.mp4")).unwrap().size, [256, 256]);
    assert!(!labelled.join("cam_2.mp4").exists());

    // Bad input, each named.
    let message = fail(&["label", "--run", "run", "--session", "s09-d1"], root);
    assert!(
        message.contains("s09-d1") && message.contains(&first),
        "{message}"
    );
    let message = fail(&["label", "--run", "run", "--cameras", "cam_7"], root);
    assert!(
        message.contains("cam_7") && message.contains("cam_1, cam_2, cam_3"),
        "{message}"
    );
    let partial = root.join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    std::fs::copy(
        predictions.join(format!("{first}.npz")),
        partial.join(format!("{first}.npz")),
    )
    .unwrap();
    let second = &dataset.sessions[1].name;
    let message = fail(&["label", "--run", "run", "--predictions", "partial"], root);
    assert!(
        message.contains(second.as_str()) && message.contains("no predictions"),
        "{message}"
    );
    // The same recording, 6 frames long: shorter than the 12 predicted.
    synth(root, "6", "short");
    let message = fail(&["label", "--run", "run", "--data", "short"], root);
    assert!(
        message.contains("frame 11") && message.contains("6 frames"),
        "{message}"
    );

    // A broken metadata.toml stops only the predictions that record it, the NWB files, and
    // is named; the others are written without opening it.
    std::fs::write(
        root.join("synth/metadata.toml"),
        "[subject]\nsex = \"female\"\n",
    )
    .unwrap();
    let message = fail(
        &[
            "predict", "--run", "run", "--format", "nwb", "--out", "nwb-only",
        ],
        root,
    );
    assert!(
        message.contains("metadata.toml") && message.contains("\"female\""),
        "{message}"
    );
    assert!(!root.join("nwb-only").exists());
    succeed(&["predict", "--run", "run", "--out", "plain"], root);
    assert!(root.join("plain").join(format!("{first}.npz")).is_file());
}
