//! Fuzzing the MATLAB v5 reader and the DANNCE / Rat7M calibration readers on stable Rust:
//! byte mutations of the MAT fixtures (the compressed ones also unpacked, so that mutations
//! reach the array structure inside), every truncation and every byte flip. Every input must
//! parse or fail with an error naming the file, never panic; a calibration read from a cut
//! file must be the whole file's (a cut inside a variable is never read as valid).
//! `PROPTEST_CASES` sets the number of random inputs (256 by default).

use geometry::calib::{self, dannce, rat7m, LoadOptions};
use geometry::matv5::{self, MatError};
use mutate::{config, mutate, mutation};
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
