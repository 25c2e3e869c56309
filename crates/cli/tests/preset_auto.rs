//! `train --preset auto` (the default) run as a user would: it locates the subject where the
//! dataset has no track, trains `cpu-subject` when the subject's cube is small against the
//! room cube and `cpu-room` when not, says so in one line and records it in the run; a named
//! preset does neither, and a bad override is refused before any locating.

mod common;

use common::{bkind3d, fail, small_synth};
use std::path::Path;

/// A small dataset in `dir`, without subject tracks.
fn dataset(dir: &Path) {
    common::succeed(&small_synth("d", "40"), dir);
}

/// Trains one step into `out` with `extra` arguments; stderr and the run's config.toml.
fn train(dir: &Path, out: &str, extra: &[&str]) -> (String, String) {
    let mut args = vec!["train", "--data", "d", "--steps", "1", "--device", "cpu"];
    args.extend_from_slice(&["--out", out]);
    args.extend_from_slice(extra);
    let output = bkind3d(&args, dir);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{args:?} failed:\n{stderr}");
    let config = std::fs::read_to_string(dir.join(out).join("config.toml")).unwrap();
    (stderr, config)
}

#[test]
fn auto_follows_a_small_subject_and_keeps_the_room_cube_for_a_large_one() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path());
    // The synthetic arena's room cube is 1000 mm: a 300 mm subject cube is 0.30 of it.
    let (said, config) = train(dir.path(), "small", &["--subject-side", "300"]);
    assert!(
        said.contains("located the subject in 2 session(s)"),
        "{said}"
    );
    let line = "--preset auto: cpu-subject, as the subject's cube (300 mm) is 0.30 of the room \
                cube's side (1000 mm), at most 0.8";
    assert!(said.contains(line), "{said}");
    assert!(config.contains("name = \"cpu-subject\""), "{config}");
    assert!(config.contains(&format!("choice = \"{line}")), "{config}");
    assert!(config.contains("cube = \"subject\""), "{config}");
    // The tracks are there now: no second locating, and a 900 mm subject cube keeps the room.
    let (said, config) = train(dir.path(), "large", &["--subject-side", "900"]);
    assert!(!said.contains("located the subject"), "{said}");
    assert!(
        said.contains("--preset auto: cpu-room, as the subject's cube (900 mm) is 0.90"),
        "{said}"
    );
    assert!(config.contains("name = \"cpu-room\""), "{config}");
    assert!(config.contains("cube = \"room\""), "{config}");
}

#[test]
fn a_named_preset_locates_nothing_and_records_no_choice() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path());
    let (said, config) = train(dir.path(), "run", &["--preset", "smoke"]);
    assert!(!said.contains("--preset auto"), "{said}");
    assert!(!config.contains("choice ="), "{config}");
    assert!(!dir.path().join("d/bkind3d-locate").exists());
}

#[test]
fn a_bad_override_or_an_existing_run_is_refused_before_locating() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path());
    let said = fail(
        &[
            "train",
            "--data",
            "d",
            "--out",
            "run",
            "--set",
            "model.nonsense=1",
        ],
        dir.path(),
    );
    assert!(said.contains("model.nonsense"), "{said}");
    assert!(!dir.path().join("d/bkind3d-locate").exists());
    train(dir.path(), "run", &["--preset", "smoke"]);
    let said = fail(&["train", "--data", "d", "--out", "run"], dir.path());
    assert!(said.contains("run"), "{said}");
    assert!(!dir.path().join("d/bkind3d-locate").exists());
}
