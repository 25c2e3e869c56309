//! The keypoint file formats: numpy-written `.npz` read in Rust, the Rust writer's bytes pinned
//! (numpy loads that file: `python tools/gen_eval_fixtures.py --check-rust`), pose CSVs of both
//! layouts, `skeleton.toml`.

use geometry::Distortion;
use pose::npz::{read_npz, write_npz};
use pose::PoseSequence;
use pose::{
    read_keypoint_archive, read_pose3d_csv, read_pose_csv, read_skeleton, write_keypoint_archive,
    write_pose3d_csv, write_pose_csv, write_skeleton, KeypointArchive, LearnedSkeleton, Pose3d,
};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bkind3d-eval-formats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn numbers(value: &Value) -> Vec<f64> {
    match value {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        Value::Bool(b) => vec![f64::from(u8::from(*b))],
        Value::Null => vec![f64::NAN],
        other => panic!("not numeric: {other}"),
    }
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

/// Equal up to serde_json's last-digit float parsing.
fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-14 * x.abs().max(1.0) || (x.is_nan() && y.is_nan()))
}

fn check_numpy_archive(archive: &KeypointArchive) {
    let expected: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("numpy_written.json")).unwrap())
            .unwrap();
    let k = &archive.keypoints;
    assert_eq!((k.num_frames(), k.num_joints()), (4, 3));
    assert!(close(
        k.positions.as_flattened(),
        &numbers(&expected["keypoints"])
    ));
    assert!(k.positions[2 * 3 + 1][0].is_nan());
    assert_eq!(k.frames, [10, 11, 13, 20]);
    assert_eq!(k.joint_names, ["kp00", "kp01", "tail_base"]);
    assert_eq!(archive.edges, [[0, 1], [1, 2]]);
    assert_eq!(archive.edge_weights, [0.75, 1.5]);
    let cams = &archive.cameras;
    assert_eq!(cams.len(), 2);
    assert_eq!(
        (cams[0].name.as_str(), cams[1].name.as_str()),
        ("cam_1", "Camera10")
    );
    assert_eq!(cams[1].size, [1328, 1048]);
    assert_eq!((cams[0].k[(0, 2)], cams[0].k[(1, 1)]), (320.0, 510.0));
    assert_eq!(
        cams[0].distortion,
        Distortion::Pinhole([0.1, -0.05, 0.001, 0.002, 0.01])
    );
    assert_eq!(
        cams[1].distortion,
        Distortion::Fisheye([0.2, 0.03, -0.01, 0.004])
    );
    let r_rows: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|ij| cams[1].r[ij])
        .collect();
    assert!(close(&r_rows, &numbers(&expected["camera_rotations"])[9..]));
    assert_eq!(cams[1].t.as_slice(), [100.0, -50.0, 1500.0]);
}

#[test]
fn numpy_written_archives_load() {
    check_numpy_archive(&read_keypoint_archive(&fixture("numpy_written.npz")).unwrap());
    check_numpy_archive(&read_keypoint_archive(&fixture("numpy_written_compressed.npz")).unwrap());
}

/// The Rust writer's bytes are pinned to the committed `rust_written.npz`, which numpy loads
/// (`--check-rust`). `BKIND3D_BLESS=1` rewrites the committed file.
#[test]
fn the_rust_writer_round_trips_and_its_bytes_are_pinned() {
    let archive = read_keypoint_archive(&fixture("numpy_written.npz")).unwrap();
    let out = scratch("rust_written.npz");
    write_keypoint_archive(&out, &archive).unwrap();
    let back = read_keypoint_archive(&out).unwrap();
    assert!(same(
        back.keypoints.positions.as_flattened(),
        archive.keypoints.positions.as_flattened()
    ));
    assert_eq!(
        (back.keypoints.frames.clone(), back.cameras.clone()),
        (archive.keypoints.frames.clone(), archive.cameras.clone())
    );
    assert_eq!(back.edges, archive.edges);
    // Same arrays, names and dtypes as numpy's file.
    let ours = read_npz(&out).unwrap();
    let numpy = read_npz(&fixture("numpy_written.npz")).unwrap();
    assert_eq!(
        ours.keys().collect::<Vec<_>>(),
        numpy.keys().collect::<Vec<_>>()
    );
    for (name, array) in &numpy {
        assert_eq!(ours[name].shape, array.shape, "{name}");
    }
    let bytes = std::fs::read(&out).unwrap();
    if std::env::var_os("BKIND3D_BLESS").is_some() {
        std::fs::write(fixture("rust_written.npz"), &bytes).unwrap();
    }
    let pinned = std::fs::read(fixture("rust_written.npz")).expect("committed rust_written.npz");
    assert!(
        bytes == pinned,
        "the writer's output changed; rerun with BKIND3D_BLESS=1 and --check-rust"
    );
}

#[test]
fn a_minimal_npz_of_another_tool_loads_with_defaults() {
    let path = scratch("other_tool.npz");
    let keypoints = pose::npy::NpyArray::new(
        vec![2, 1, 3],
        pose::npy::NpyData::Float(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
    )
    .unwrap();
    write_npz(
        &path,
        &[("keypoints".to_string(), keypoints)].into_iter().collect(),
    )
    .unwrap();
    let archive = read_keypoint_archive(&path).unwrap();
    assert_eq!(archive.keypoints.frames, [0, 1]);
    assert_eq!(archive.keypoints.joint_names, ["kp00"]);
    assert!(archive.edges.is_empty() && archive.cameras.is_empty());
    let bad = scratch("bad.npz");
    std::fs::write(&bad, b"not a zip").unwrap();
    let error = read_keypoint_archive(&bad).unwrap_err().to_string();
    assert!(
        error.contains("bad.npz") && error.contains("zip"),
        "{error}"
    );
}

fn sample() -> PoseSequence {
    let mut positions = vec![
        [1.5, -2.25, 1e-9],
        [3.0, 4.0, 5.0],
        [0.1, 0.2, 0.3],
        [7.0, 8.0, 9.0],
    ];
    positions[2][1] = f64::NAN;
    PoseSequence::new(
        vec!["nose".into(), "tail_base".into()],
        vec![3, 8],
        positions,
    )
    .unwrap()
}

#[test]
fn ground_truth_csv_round_trips() {
    let path = scratch("truth.csv");
    write_pose_csv(&path, &sample()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with(
        "frame,nose_x,nose_y,nose_z,tail_base_x,tail_base_y,tail_base_z\n3,1.5,-2.25,"
    ));
    let back = read_pose_csv(&path).unwrap();
    assert_eq!(back.joint_names, sample().joint_names);
    assert_eq!(back.frames, [3, 8]);
    assert!(same(
        back.positions.as_flattened(),
        sample().positions.as_flattened()
    ));
}

#[test]
fn anipose_pose3d_csv_has_the_anipose_columns_and_round_trips() {
    let path = scratch("pose3d.csv");
    let table = Pose3d {
        poses: sample(),
        error: vec![0.5, 1.25, f64::NAN, 2.0],
        ncams: vec![3, 2, 0, 4],
        score: vec![0.9, 0.8, 0.0, 1.0],
    };
    write_pose3d_csv(&path, &table).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "nose_x,nose_y,nose_z,nose_error,nose_ncams,nose_score,\
         tail_base_x,tail_base_y,tail_base_z,tail_base_error,tail_base_ncams,tail_base_score,\
         M_00,M_01,M_02,M_10,M_11,M_12,M_20,M_21,M_22,center_0,center_1,center_2,fnum"
    );
    assert!(text
        .lines()
        .nth(1)
        .unwrap()
        .ends_with(",1,0,0,0,1,0,0,0,1,0.0,0.0,0.0,3"));
    let back = read_pose3d_csv(&path).unwrap();
    assert!(same(
        back.poses.positions.as_flattened(),
        sample().positions.as_flattened()
    ));
    assert_eq!(back.poses.frames, [3, 8]);
    assert!(same(&back.error, &table.error));
    assert_eq!(back.ncams, table.ncams);
    assert_eq!(back.score, table.score);
}

#[test]
fn pandas_style_csvs_with_empty_cells_and_float_frames_read() {
    let path = scratch("pandas.csv");
    std::fs::write(
        &path,
        "a_x,a_y,a_z,a_score,M_00,fnum\n1.0,,3.0,0.5,1.0,0.0\n4,5,6,,1,1\n",
    )
    .unwrap();
    let table = read_pose3d_csv(&path).unwrap();
    assert_eq!(table.poses.frames, [0, 1]);
    assert!(table.poses.positions[0][1].is_nan());
    assert!(table.error.iter().all(|e| e.is_nan()));
    assert_eq!(table.score[0], 0.5);
}

#[test]
fn malformed_csvs_give_errors_with_file_and_line() {
    let cases = [
        ("no_frame.csv", "a_x,a_y,a_z\n1,2,3\n", "no frame column"),
        ("no_joint.csv", "frame,a_x,a_y\n0,1,2\n", "no joint columns"),
        ("short.csv", "frame,a_x,a_y,a_z\n0,1,2,3\n1,1,2\n", "line 3"),
        ("text.csv", "frame,a_x,a_y,a_z\n0,1,two,3\n", "\"two\""),
        (
            "frame.csv",
            "frame,a_x,a_y,a_z\n0.5,1,2,3\n",
            "not a non-negative integer",
        ),
        (
            "repeat.csv",
            "frame,a_x,a_y,a_z\n4,1,2,3\n4,1,2,3\n",
            "frame 4 appears more than once",
        ),
        ("empty.csv", "", "empty file"),
    ];
    for (name, text, expected) in cases {
        let path = scratch(name);
        std::fs::write(&path, text).unwrap();
        let error = read_pose_csv(&path).unwrap_err().to_string();
        assert!(
            error.contains(name) && error.contains(expected),
            "{name}: {error}"
        );
    }
    let missing = read_pose_csv(&scratch("does_not_exist.csv"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("does_not_exist.csv"), "{missing}");
}

#[test]
fn skeleton_toml_round_trips_with_mean_lengths() {
    let poses = PoseSequence::new(
        PoseSequence::keypoint_names(3),
        vec![0, 1],
        vec![
            [0.0; 3],
            [3.0, 4.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0; 3],
            [6.0, 8.0, 0.0],
            [f64::NAN; 3],
        ],
    )
    .unwrap();
    let skeleton = LearnedSkeleton::measure(&poses, &[[0, 1], [0, 2]], &[0.5, 2.0]).unwrap();
    assert_eq!(skeleton.edges[0].mean_length, 7.5);
    assert_eq!(skeleton.edges[1].mean_length, 1.0);
    assert_eq!(
        (skeleton.edges[0].a.as_str(), skeleton.edges[0].b.as_str()),
        ("kp00", "kp01")
    );
    assert!(LearnedSkeleton::measure(&poses, &[[0, 3]], &[1.0]).is_none());
    let path = scratch("skeleton.toml");
    write_skeleton(&path, &skeleton).unwrap();
    assert_eq!(read_skeleton(&path).unwrap(), skeleton);
    assert_eq!(skeleton.edge_indices().unwrap(), [[0, 1], [0, 2]]);
    std::fs::write(
        &path,
        "keypoints = [\"a\"]\n[[edges]]\na = \"a\"\nb = \"z\"\nweight = 1.0\nmean_length = 2.0\n",
    )
    .unwrap();
    assert!(read_skeleton(&path)
        .unwrap_err()
        .to_string()
        .contains("not in `keypoints`"));
}
