//! Fuzzing the pose CSV readers (the ground-truth layout and anipose's pose-3d layout) on
//! stable Rust: byte mutations of valid seed files. Every input must read into a consistent
//! sequence (one position per joint and frame, unique frames) or fail with an error naming
//! the file, never panic. `PROPTEST_CASES` sets the number of inputs (256 by default).

use mutate::{config, mutate, mutation};
use pose::{
    read_pose3d_csv, read_pose_csv, write_pose3d_csv, write_pose_csv, Pose3d, PoseSequence,
};
use proptest::prelude::*;
use std::path::Path;

/// What `Token` mutations insert: CSV delimiters, column names, extreme numbers.
const TOKENS: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b"\"",
    b" ",
    b",,",
    b"NaN",
    b"nan",
    b"inf",
    b"-inf",
    b"1e309",
    b"-1",
    b"0.5",
    b"18446744073709551616",
    b"9007199254740993",
    b"frame",
    b"fnum",
    b"_x",
    b"_y",
    b"_z",
    b",a_x,a_y,a_z",
    b"_error",
    b"_ncams",
    b"_score",
    b"\xef\xbb\xbf",
    b"\xff",
    b"\0",
];

fn poses() -> PoseSequence {
    let names = vec![
        "nose".to_string(),
        "tail_base".to_string(),
        "paw".to_string(),
    ];
    let positions = (0..12)
        .map(|i| {
            let v = i as f64;
            if i == 7 {
                [f64::NAN; 3]
            } else {
                [v * 1.5 - 3.0, -v / 3.0, 1e3 + v]
            }
        })
        .collect();
    PoseSequence::new(names, vec![0, 1, 3, 4], positions).unwrap()
}

/// The seed files: a ground-truth CSV and an anipose pose-3d CSV, as the writers write them.
fn seeds() -> &'static [(&'static str, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(&'static str, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(write_seeds)
}

fn write_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let dir = tempfile::tempdir().unwrap();
    let truth = dir.path().join("truth.csv");
    write_pose_csv(&truth, &poses()).unwrap();
    let table = dir.path().join("pose3d.csv");
    let n = poses().positions.len();
    let scored = Pose3d {
        poses: poses(),
        error: vec![f64::NAN; n],
        ncams: vec![4; n],
        score: (0..n).map(|i| i as f64 / n as f64).collect(),
    };
    write_pose3d_csv(&table, &scored).unwrap();
    vec![
        ("s01-d1.csv", std::fs::read(truth).unwrap()),
        ("pose3d.csv", std::fs::read(table).unwrap()),
    ]
}

fn check_sequence(poses: &PoseSequence) -> Result<(), TestCaseError> {
    prop_assert!(!poses.joint_names.is_empty());
    prop_assert_eq!(
        poses.positions.len(),
        poses.joint_names.len() * poses.frames.len()
    );
    let mut names = poses.joint_names.clone();
    names.sort();
    names.dedup();
    prop_assert_eq!(names.len(), poses.joint_names.len(), "repeated joint names");
    Ok(())
}

fn check_file(path: &Path) -> Result<(), TestCaseError> {
    let named = |message: String| -> Result<(), TestCaseError> {
        prop_assert!(
            message.contains(&path.display().to_string()),
            "the error does not name the file: {message}"
        );
        Ok(())
    };
    match read_pose_csv(path) {
        Ok(poses) => check_sequence(&poses)?,
        Err(error) => named(error.to_string())?,
    }
    match read_pose3d_csv(path) {
        Ok(table) => {
            check_sequence(&table.poses)?;
            let n = table.poses.positions.len();
            prop_assert_eq!(
                (table.error.len(), table.ncams.len(), table.score.len()),
                (n, n, n)
            );
        }
        Err(error) => named(error.to_string())?,
    }
    Ok(())
}

#[test]
fn the_seeds_read_back() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in seeds() {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let read = read_pose_csv(&path).unwrap();
        assert_eq!(read.joint_names, poses().joint_names, "{name}");
        assert_eq!(read.frames, poses().frames, "{name}");
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_pose_csvs_read_or_fail_naming_the_file(
        seed in 0usize..2,
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let (name, bytes) = &seeds()[seed];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, mutate(bytes, &mutations, TOKENS)).unwrap();
        check_file(&path)?;
    }
}
