//! Fuzzing the pose CSV readers (the ground-truth layout and anipose's pose-3d layout) on
//! stable Rust: byte mutations of valid seed files. Every input must read into a consistent
//! sequence (one position per joint and frame, unique frames) or fail with an error naming
//! the file, never panic. `PROPTEST_CASES` sets the number of inputs (256 by default).

use pose::{
    read_pose3d_csv, read_pose_csv, write_pose3d_csv, write_pose_csv, Pose3d, PoseSequence,
};
use proptest::prelude::*;
use proptest::sample::Index;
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

// --- byte mutations of seed files (the same helper in every crate's fuzz_*.rs) ---

/// One edit of a seed file.
#[derive(Clone, Debug)]
enum Mutation {
    /// XOR one byte with a one-bit mask.
    Flip(Index, u8),
    /// Overwrite one byte.
    Set(Index, u8),
    /// Insert bytes.
    Insert(Index, Vec<u8>),
    /// Insert a token of the format (a delimiter, a keyword, an extreme number).
    Token(Index, Index),
    /// Delete up to n bytes.
    Delete(Index, usize),
    /// Repeat up to n bytes in place.
    Duplicate(Index, usize),
    /// Cut the file.
    Truncate(Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<Index>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip(at, 1 << bit)),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(at, b)| Mutation::Set(at, b)),
        1 => (any::<Index>(), proptest::collection::vec(any::<u8>(), 1..6))
            .prop_map(|(at, bytes)| Mutation::Insert(at, bytes)),
        3 => (any::<Index>(), any::<Index>()).prop_map(|(at, token)| Mutation::Token(at, token)),
        2 => (any::<Index>(), 1usize..64).prop_map(|(at, n)| Mutation::Delete(at, n)),
        1 => (any::<Index>(), 1usize..64).prop_map(|(at, n)| Mutation::Duplicate(at, n)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
    ]
}

/// `seed` with `mutations` applied in order (`tokens`: what `Token` inserts).
fn mutate(seed: &[u8], mutations: &[Mutation], tokens: &[&[u8]]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for m in mutations {
        let len = bytes.len();
        let at = |i: &Index| if len == 0 { 0 } else { i.index(len) };
        match m {
            Mutation::Flip(i, mask) if len > 0 => bytes[at(i)] ^= mask,
            Mutation::Set(i, b) if len > 0 => bytes[at(i)] = *b,
            Mutation::Insert(i, new) => {
                let p = at(i);
                bytes.splice(p..p, new.iter().copied());
            }
            Mutation::Token(i, t) if !tokens.is_empty() => {
                let p = at(i);
                bytes.splice(p..p, tokens[t.index(tokens.len())].iter().copied());
            }
            Mutation::Delete(i, n) if len > 0 => {
                let p = at(i);
                bytes.drain(p..(p + n).min(len));
            }
            Mutation::Duplicate(i, n) if len > 0 => {
                let p = at(i);
                let copy: Vec<u8> = bytes[p..(p + n).min(len)].to_vec();
                bytes.splice(p..p, copy);
            }
            Mutation::Truncate(i) => bytes.truncate(at(i)),
            _ => {}
        }
    }
    bytes
}

/// The run's settings: `PROPTEST_CASES` cases (256 by default; `tools/fuzz_long.sh` sets
/// more), no regression files written into the source tree (a failure prints its input).
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
