//! A predictions manifest written by an earlier bkind3d still reads, and this one writes the
//! same text for it: `tests/fixtures/manifest.toml` is the manifest of `bkind3d predict --run
//! run-base` at commit 8df4763, on the tiny run that `crates/run/tests/earlier_runs.rs`
//! describes.

use predictions::{Format, Manifest, MANIFEST};

const FIXTURE: &str = include_str!("fixtures/manifest.toml");

#[test]
fn an_earlier_manifest_reads_and_writes_back_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(MANIFEST), FIXTURE).unwrap();
    let manifest = Manifest::read(dir.path()).unwrap();
    assert_eq!(toml::to_string_pretty(&manifest).unwrap(), FIXTURE);
    assert_eq!(
        manifest.weights,
        std::path::Path::new("run-base/final.json")
    );
    assert_eq!((manifest.step, manifest.keypoints), (3, 4));
    assert_eq!(manifest.cameras, ["cam_1", "cam_2", "cam_3"]);
    assert_eq!(manifest.sessions, ["s01-d1", "s02-d1"]);
    assert_eq!(manifest.formats, Format::DEFAULT);
}

/// A folder as earlier versions wrote it: `_error` NaN in the pose-3d CSV, the DeepLabCut-3D
/// CSVs in `dlc3d/` inside, no npz (removed by the user): its keypoints and confidence read.
#[test]
fn an_earlier_folder_with_nan_errors_and_dlc3d_inside_still_reads() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(MANIFEST), FIXTURE).unwrap();
    let poses = pose::PoseSequence::new(
        pose::PoseSequence::keypoint_names(2),
        vec![0, 1],
        vec![
            [1.0, 2.0, 3.0],
            [4.0, 5.0, 6.0],
            [7.0, 8.0, 9.0],
            [f64::NAN; 3],
        ],
    )
    .unwrap();
    let table = pose::Pose3d {
        poses: poses.clone(),
        error: vec![f64::NAN; 4],
        ncams: vec![3; 4],
        score: vec![0.5, 0.25, 0.125, f64::NAN],
    };
    pose::write_pose3d_csv(&dir.path().join("s01-d1.csv"), &table).unwrap();
    std::fs::create_dir(dir.path().join("dlc3d")).unwrap();
    export::write_dlc3d_csv(&dir.path().join("dlc3d/s01-d1.csv"), &poses, "bkind3d").unwrap();
    let read = predictions::read_session(dir.path(), "s01-d1")
        .unwrap()
        .unwrap();
    assert_eq!(read.poses.frames, poses.frames);
    assert_eq!(read.poses.positions[..3], poses.positions[..3]);
    assert_eq!(read.confidence.unwrap()[..3], [0.5, 0.25, 0.125]);
    assert_eq!(Manifest::read(dir.path()).unwrap().sessions[0], "s01-d1");
}
