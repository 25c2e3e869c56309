//! Fuzzing the `split.toml` and the discovered `skeleton.toml` readers on stable Rust: byte
//! mutations of what the writers write. Every input must read into a consistent value (a
//! split without repeated or shared sessions; a skeleton whose edges name its keypoints) or
//! fail with an error naming the file, never panic. `PROPTEST_CASES` sets the number of
//! inputs (256 by default).

use mutate::{config, mutate, mutation};
use pose::{
    read_skeleton, read_split, write_skeleton, write_split, LearnedSkeleton, SkeletonEdge, Split,
};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// What `Token` mutations insert: TOML delimiters, keys and extreme values.
const TOKENS: &[&[u8]] = &[
    b"[",
    b"]",
    b"[[",
    b"]]",
    b"{",
    b"}",
    b"=",
    b",",
    b"\"",
    b"'",
    b"\n",
    b"#",
    b".",
    b"nan",
    b"inf",
    b"1e309",
    b"-0.0",
    b"9223372036854775808",
    b"true",
    b"train = ",
    b"test = ",
    b"[[edges]]\n",
    b"a = ",
    b"b = ",
    b"weight = ",
    b"keypoints = ",
    b"\"\"",
    b"\xff",
    b"\0",
    b"\\u0000",
];

fn seeds() -> &'static [(&'static str, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(&'static str, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(write_seeds)
}

fn write_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let dir = tempfile::tempdir().unwrap();
    let split_path = dir.path().join("split.toml");
    let split = Split {
        train: vec!["s01-d1".into(), "s02-d1".into(), "s03-d1".into()],
        validation: vec!["s05-d1".into()],
        test: vec!["s04-d1".into()],
    };
    let subjects = BTreeMap::from([
        ("s01-d1".to_string(), "subject01".to_string()),
        ("s04-d1".to_string(), "subject04".to_string()),
    ]);
    write_split(&split_path, &split, &subjects).unwrap();
    let skeleton_path = dir.path().join("skeleton.toml");
    let edge = |a: &str, b: &str, weight: f64, mean_length: f64| SkeletonEdge {
        a: a.into(),
        b: b.into(),
        weight,
        mean_length,
    };
    let skeleton = LearnedSkeleton {
        keypoints: vec!["kp00".into(), "kp01".into(), "kp02".into()],
        edges: vec![
            edge("kp00", "kp01", 0.75, 41.5),
            edge("kp01", "kp02", 0.25, 12.0),
        ],
    };
    write_skeleton(&skeleton_path, &skeleton).unwrap();
    vec![
        ("split.toml", std::fs::read(split_path).unwrap()),
        ("skeleton.toml", std::fs::read(skeleton_path).unwrap()),
    ]
}

fn named(message: String, path: &Path) -> Result<(), TestCaseError> {
    prop_assert!(
        message.contains(&path.display().to_string()),
        "the error does not name the file: {message}"
    );
    Ok(())
}

fn check_file(path: &Path) -> Result<(), TestCaseError> {
    match read_split(path) {
        Ok(split) => {
            let mut all: Vec<&String> = split.train.iter().chain(&split.test).collect();
            let n = all.len();
            all.sort();
            all.dedup();
            prop_assert_eq!(all.len(), n, "a session listed twice: {:?}", split);
        }
        Err(error) => named(error.to_string(), path)?,
    }
    match read_skeleton(path) {
        Ok(skeleton) => prop_assert!(skeleton.edge_indices().is_some()),
        Err(error) => named(error.to_string(), path)?,
    }
    Ok(())
}

#[test]
fn the_seeds_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let [(split, split_bytes), (skeleton, skeleton_bytes)] =
        <[_; 2]>::try_from(write_seeds()).unwrap();
    std::fs::write(dir.path().join(split), split_bytes).unwrap();
    std::fs::write(dir.path().join(skeleton), skeleton_bytes).unwrap();
    assert_eq!(
        read_split(&dir.path().join(split)).unwrap().test,
        ["s04-d1"]
    );
    assert_eq!(
        read_skeleton(&dir.path().join(skeleton))
            .unwrap()
            .edges
            .len(),
        2
    );
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_splits_and_skeletons_read_or_fail_naming_the_file(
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
