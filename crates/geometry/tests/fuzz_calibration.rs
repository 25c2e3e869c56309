//! Fuzzing the TOML calibration readers (anipose / aniposelib `calibration.toml`, Pose2Sim
//! `Calib.toml`) on stable Rust: byte mutations of valid seed files (bit flips, bytes set,
//! inserted or deleted, TOML tokens inserted, repeats, cuts). Every input must give a rig
//! whose cameras all pass `Camera::validate`, or an error naming the file (and, for a TOML
//! syntax error, the line and column); never a panic. `PROPTEST_CASES` sets the number of
//! inputs (256 by default; `tools/fuzz_long.sh` runs many more).

use geometry::calib::{self, anipose, CalibError};
use mutate::{config, mutate, mutation};
use nalgebra::Point3;
use proptest::prelude::*;
use std::path::Path;

const ANIPOSE: &str = r#"
[cam_0]
name = "A"
size = [ 1280, 1024,]
matrix = [ [ 1000.5, 0.0, 639.5,], [ 0.0, 1001.0, 511.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.21, 0.04, 0.001, -0.002, 0.0,]
rotation = [ 0.1, -0.2, 0.3,]
translation = [ 10.0, -20.0, 1500.0,]

[cam_1]
name = "B"
size = [ 1280, 1024,]
matrix = [ [ 800.0, 0.0, 640.0,], [ 0.0, 800.0, 512.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ 0.05, -0.01, 0.002, 0.0003,]
rotation = [ 0.0, 1.5, 0.0,]
translation = [ 0.0, 0.0, 1200.0,]
fisheye = true

[metadata]
adjusted = false
error = 0.41
"#;

const POSE2SIM: &str = r#"
[cam_01]
name = "cam_01"
size = [ 1920.0, 1080.0]
matrix = [ [ 1206.8, 0.0, 959.5], [ 0.0, 1206.8, 539.5], [ 0.0, 0.0, 1.0]]
distortions = [ -0.046, 0.0029, 0.0001, -0.0002]
rotation = [ [ 0.0, -1.0, 0.0], [ 1.0, 0.0, 0.0], [ 0.0, 0.0, 1.0]]
translation = [ 0.61, 0.44, 4.41]
fisheye = false

[cam_02]
name = "cam_02"
size = [ 1920.0, 1080.0]
matrix = [ [ 1201.5, 0.0, 959.5], [ 0.0, 1201.5, 539.5], [ 0.0, 0.0, 1.0]]
distortions = [ -0.05, 0.004, 0.0, 0.0]
rotation = [ 1.1, 0.72, -0.45]
translation = [ -0.2, 0.5, 4.0]
fisheye = false

[metadata]
adjusted = false
error = 0.0
"#;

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
    b"-",
    b"nan",
    b"inf",
    b"-inf",
    b"1e308",
    b"1e309",
    b"1e30",
    b"-0.0",
    b"0",
    b"4294967296",
    b"9223372036854775807",
    b"18446744073709551616",
    b"true",
    b"false",
    b"\"\"\"",
    b"[cam_9]\n",
    b"name = ",
    b"size = ",
    b"matrix = ",
    b"rotation = ",
    b"fisheye = true\n",
    b"distortions = [1e30]\n",
    b"\xff\xfe",
    b"\0",
    b"\\u0000",
];

fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    let rig = anipose::from_toml_str(ANIPOSE, Path::new("seed.toml")).expect("seed parses");
    vec![
        ("calibration.toml", ANIPOSE.as_bytes().to_vec()),
        ("Calib_board.toml", POSE2SIM.as_bytes().to_vec()),
        ("written.toml", anipose::to_toml_string(&rig).into_bytes()),
    ]
}

/// Checks one input read from text: a usable rig, or an error naming the file.
fn check_text(bytes: &[u8], name: &str) -> Result<(), TestCaseError> {
    let path = Path::new("fuzz").join(name);
    let text = String::from_utf8_lossy(bytes);
    match anipose::from_toml_str(&text, &path) {
        Ok(rig) => check_rig(&rig)?,
        Err(error) => check_error(&error, &path)?,
    }
    Ok(())
}

fn check_rig(rig: &geometry::Rig) -> Result<(), TestCaseError> {
    prop_assert!(!rig.is_empty());
    for camera in rig.cameras() {
        prop_assert!(camera.validate().is_ok(), "{:?}", camera.validate());
        // Projection must not panic on any camera the reader accepts.
        let _ = camera.project(&Point3::new(0.0, 0.0, 0.0));
        let _ = camera.project(&Point3::new(1e6, -1e6, 1e6));
    }
    Ok(())
}

fn check_error(error: &CalibError, path: &Path) -> Result<(), TestCaseError> {
    let message = error.to_string();
    prop_assert!(
        message.contains(&path.display().to_string()),
        "the error does not name the file: {message}"
    );
    if let CalibError::Syntax { problem, .. } = error {
        if problem.starts_with("not valid TOML") {
            prop_assert!(problem.contains("line "), "no line: {message}");
        }
    }
    Ok(())
}

#[test]
fn every_seed_reads() {
    for (name, bytes) in seeds() {
        let text = String::from_utf8(bytes).unwrap();
        let rig = anipose::from_toml_str(&text, Path::new(name)).unwrap();
        assert_eq!(rig.len(), 2, "{name}");
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_toml_calibrations_read_or_fail_naming_the_file(
        seed in 0usize..3,
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let (name, bytes) = &seeds()[seed];
        check_text(&mutate(bytes, &mutations, TOKENS), name)?;
    }

    #[test]
    fn mutated_calibration_files_load_or_fail_naming_the_file(
        seed in 0usize..3,
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        // Through the file and format detection (`calib::load`), as `calib info` reads.
        let (name, bytes) = &seeds()[seed];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, mutate(bytes, &mutations, TOKENS)).unwrap();
        match calib::load(&path) {
            Ok(calibration) => check_rig(&calibration.rig)?,
            Err(error) => check_error(&error, &path)?,
        }
    }
}
