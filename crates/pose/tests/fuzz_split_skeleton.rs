//! Fuzzing the `split.toml` and the discovered `skeleton.toml` readers on stable Rust: byte
//! mutations of what the writers write. Every input must read into a consistent value (a
//! split without repeated or shared sessions; a skeleton whose edges name its keypoints) or
//! fail with an error naming the file, never panic. `PROPTEST_CASES` sets the number of
//! inputs (256 by default).

use pose::{
    read_skeleton, read_split, write_skeleton, write_split, LearnedSkeleton, SkeletonEdge, Split,
};
use proptest::prelude::*;
use proptest::sample::Index;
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
