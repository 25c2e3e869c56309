//! Fuzzing the MATLAB v5 reader and the DANNCE / Rat7M calibration readers on stable Rust:
//! byte mutations of the MAT fixtures (the compressed ones also unpacked, so that mutations
//! reach the array structure inside), every truncation and every byte flip. Every input must
//! parse or fail with an error naming the file, never panic; a calibration read from a cut
//! file must be the whole file's (a cut inside a variable is never read as valid).
//! `PROPTEST_CASES` sets the number of random inputs (256 by default).

use geometry::calib::{self, dannce, rat7m, LoadOptions};
use geometry::matv5::{self, MatError};
use proptest::prelude::*;
use proptest::sample::Index;
use std::io::Read;
use std::path::{Path, PathBuf};

const FIXTURES: &[&str] = &[
    "rat7m_like.mat",
    "rat7m_like_compressed.mat",
    "dannce_like.mat",
    "dannce_like_compressed.mat",
    "matv5_types.mat",
    "matv5_types_compressed.mat",
    "bad_dannce_k_shape.mat",
    "bad_rat7m_missing_field.mat",
];

/// What `Token` mutations insert: MAT tags and extreme 32-bit values.
const TOKENS: &[&[u8]] = &[
    &[0xff, 0xff, 0xff, 0xff],
    &[0xff, 0xff, 0xff, 0x7f],
    &[0, 0, 0, 0x80],
    &[0, 0, 0, 0],
    &[14, 0, 0, 0],
    &[15, 0, 0, 0],
    &[5, 0, 0, 0, 8, 0, 0, 0],
    &[6, 0, 0, 0, 8, 0, 0, 0],
    &[1, 0, 4, 0],
    &[9, 0, 0, 0, 0xf8, 0xff, 0xff, 0xff],
    &[0x78, 0x9c],
];

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// The file with every compressed element replaced by what it holds (8-byte aligned), so
/// that byte mutations hit the array structure instead of the zlib stream.
fn unpacked(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes[..128].to_vec();
    let mut pos = 128;
    while pos + 8 <= bytes.len() {
        let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let (kind, n) = (word(pos), word(pos + 4) as usize);
        let data = &bytes[pos + 8..pos + 8 + n];
        if kind == 15 {
            let mut inner = Vec::new();
            flate2::read::ZlibDecoder::new(data)
                .read_to_end(&mut inner)
                .unwrap();
            out.extend(inner);
            pos += 8 + n;
        } else {
            let end = (pos + 8 + n).next_multiple_of(8).min(bytes.len());
            out.extend(&bytes[pos..end]);
            pos = end;
        }
        while !out.len().is_multiple_of(8) {
            out.push(0);
        }
    }
    out
}

fn seeds() -> Vec<(String, Vec<u8>)> {
    let mut seeds = Vec::new();
    for name in FIXTURES {
        let bytes = std::fs::read(fixture(name)).unwrap();
        if name.contains("compressed") {
            seeds.push((name.replace("_compressed", "_unpacked"), unpacked(&bytes)));
        }
        seeds.push((name.to_string(), bytes));
    }
    seeds
}

const SIZE: Option<[u32; 2]> = Some([1328, 1048]);

/// Parses `bytes` as the MAT file `name` and reads both calibration layouts from it; every
/// error must name the file.
fn check(bytes: &[u8], name: &str) -> Result<(), TestCaseError> {
    let path = Path::new("fuzz").join(name);
    let named = |message: String| -> Result<(), TestCaseError> {
        prop_assert!(
            message.contains(&path.display().to_string()),
            "the error does not name the file: {message}"
        );
        Ok(())
    };
    match matv5::parse(bytes, &path) {
        Ok(mat) => {
            for result in [
                dannce::from_mat(&mat, &path, SIZE),
                rat7m::from_mat(&mat, &path, SIZE),
            ] {
                match result {
                    Ok(rig) => {
                        for camera in rig.cameras() {
                            prop_assert!(camera.validate().is_ok());
                        }
                    }
                    Err(error) => named(error.to_string())?,
                }
            }
        }
        Err(error @ MatError::Format { .. }) => named(error.to_string())?,
        Err(other) => prop_assert!(false, "not a format error: {other}"),
    }
    Ok(())
}

#[test]
fn unpacked_fixtures_read_as_the_compressed_ones() {
    for name in FIXTURES.iter().filter(|n| n.contains("compressed")) {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let path = Path::new(name);
        // Compared as text: the fixtures hold NaNs.
        assert_eq!(
            format!("{:?}", matv5::parse(&unpacked(&bytes), path).unwrap()),
            format!("{:?}", matv5::parse(&bytes, path).unwrap()),
            "{name}"
        );
    }
}

#[test]
fn every_byte_flip_of_every_fixture_is_read_or_refused_naming_the_file() {
    for (name, seed) in seeds() {
        for at in 0..seed.len() {
            let mut bytes = seed.clone();
            bytes[at] ^= 0xff;
            if let Err(failure) = check(&bytes, &name) {
                panic!("{name}, byte {at} flipped: {failure}");
            }
        }
    }
}

/// The rig `calib::load` reads from MAT bytes (DANNCE when there is `params`, else Rat7M).
fn mat_rig(bytes: &[u8], path: &Path) -> Result<geometry::Rig, String> {
    let mat = matv5::parse(bytes, path).map_err(|e| e.to_string())?;
    let rig = if mat.get("params").is_some() {
        dannce::from_mat(&mat, path, SIZE)
    } else {
        rat7m::from_mat(&mat, path, SIZE)
    };
    rig.map_err(|e| e.to_string())
}

#[test]
fn a_calibration_read_from_a_cut_file_is_the_whole_files() {
    for (name, bytes) in seeds() {
        if name.starts_with("bad_") || name.starts_with("matv5") {
            continue;
        }
        let path = Path::new(&name);
        let full = mat_rig(&bytes, path).unwrap();
        if fixture(&name).exists() {
            let options = LoadOptions { image_size: SIZE };
            assert_eq!(
                calib::load_with(&fixture(&name), &options).unwrap().rig,
                full
            );
        }
        for length in 0..bytes.len() {
            match mat_rig(&bytes[..length], path) {
                Ok(cut) => assert_eq!(cut, full, "{name} cut at byte {length}"),
                Err(message) => assert!(message.contains(&name), "{name} at {length}: {message}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_mat_files_parse_or_fail_naming_the_file(
        seed in any::<Index>(),
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let seeds = seeds();
        let (name, bytes) = &seeds[seed.index(seeds.len())];
        check(&mutate(bytes, &mutations, TOKENS), name)?;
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
