//! keypoint-MoSeq 0.8.1 loaded bkind3d's anipose pose-3d CSV (`pose::write_pose3d_csv`) and
//! its NWB file (`export::write_nwb`) with `load_keypoints` (tests/fixtures/moseq_checked.json
//! and pose3d.csv, by tools/check_exports_moseq.py); the writers still write what it loaded.

mod common;

use common::{assert_same, fixture, fixtures};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// The sample's positions as `[T][J][3]` and confidences as `[T][J]`, NaN as null.
fn sample_arrays(sample: &common::Sample) -> (Value, Value) {
    let poses = &sample.poses;
    let joints = poses.num_joints();
    let coordinates: Vec<Value> = (0..poses.num_frames())
        .map(|t| {
            json!(poses
                .pose(t)
                .iter()
                .map(|p| json!([
                    common::number(p[0]),
                    common::number(p[1]),
                    common::number(p[2])
                ]))
                .collect::<Vec<_>>())
        })
        .collect();
    let confidences: Vec<Value> = sample
        .confidence
        .chunks(joints)
        .map(|row| json!(row.iter().map(|&c| common::number(c)).collect::<Vec<_>>()))
        .collect();
    (json!(coordinates), json!(confidences))
}

#[test]
fn the_anipose_csv_is_the_file_keypoint_moseq_loaded() {
    let checked = fixture("moseq_checked.json");
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample_pose3d.csv");
    pose::write_pose3d_csv(&path, &common::pose3d(&sample)).unwrap();
    let ours = std::fs::read(&path).unwrap();
    assert_eq!(ours, std::fs::read(fixtures().join("pose3d.csv")).unwrap());
    let digest: String = Sha256::digest(&ours)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(checked["anipose_csv_sha256"], digest);

    let loaded = &checked["anipose"];
    assert_eq!(
        loaded["call"],
        "kpms.load_keypoints('sample_pose3d.csv', 'anipose')"
    );
    assert_eq!(loaded["bodyparts"], json!(sample.poses.joint_names));
    assert_eq!(
        loaded["coordinates_shape"]["sample_pose3d"],
        json!([5, 3, 3])
    );
    let (coordinates, confidences) = sample_arrays(&sample);
    assert_same(
        &coordinates,
        &loaded["coordinates"]["sample_pose3d"],
        "coordinates",
    );
    assert_same(
        &confidences,
        &loaded["confidences"]["sample_pose3d"],
        "confidences",
    );
    assert_eq!(checked["format_data"]["anipose"]["ok"], true);
}

#[test]
fn the_nwb_file_holds_what_keypoint_moseq_loaded() {
    let checked = fixture("moseq_checked.json");
    let loaded = &checked["nwb"];
    assert_eq!(loaded["call"], "kpms.load_keypoints('sample.nwb', 'nwb')");
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.nwb");
    export::write_nwb(&path, &common::full_input(&sample)).unwrap();
    let read = common::read_nwb(&path);
    let estimation = &read["pose_estimation"];
    // keypoint-MoSeq orders the bodyparts by the skeleton's nodes and stacks each series'
    // data and confidence.
    assert_eq!(loaded["bodyparts"], estimation["nodes"]);
    let bodyparts: Vec<&str> = loaded["bodyparts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    let frames = sample.poses.num_frames();
    let coordinates: Vec<Value> = (0..frames)
        .map(|t| {
            json!(bodyparts
                .iter()
                .map(|b| estimation["series"][*b]["data"][t].clone())
                .collect::<Vec<_>>())
        })
        .collect();
    let confidences: Vec<Value> = (0..frames)
        .map(|t| {
            json!(bodyparts
                .iter()
                .map(|b| estimation["series"][*b]["confidence"][t].clone())
                .collect::<Vec<_>>())
        })
        .collect();
    assert_same(
        &loaded["coordinates"]["sample"],
        &json!(coordinates),
        "coordinates",
    );
    assert_same(
        &loaded["confidences"]["sample"],
        &json!(confidences),
        "confidences",
    );
    let (expected_coordinates, expected_confidences) = sample_arrays(&sample);
    assert_same(
        &expected_coordinates,
        &loaded["coordinates"]["sample"],
        "inputs",
    );
    assert_same(
        &expected_confidences,
        &loaded["confidences"]["sample"],
        "inputs",
    );
    assert_eq!(checked["format_data"]["nwb"]["ok"], true);
    assert_eq!(
        checked["setup_project"]["bodyparts"],
        json!(sample.poses.joint_names)
    );
}

#[test]
fn the_versions_checked_are_recorded() {
    let versions = &fixture("moseq_checked.json")["versions"];
    assert_eq!(versions["keypoint-moseq"], "0.8.1");
    assert_eq!(versions["ndx-pose"], "0.4.0");
    assert_eq!(versions["pynwb"], "4.2.0");
}
