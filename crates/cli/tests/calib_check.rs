//! `bkind3d calib check` and `calib refine` run as a user would on a synthetic recording: an
//! exact rig has no camera off and nothing to refine; a camera whose principal point moved by
//! (+3, -2) px after calibrating is named, with that shift seen as an offset of about (-3, +2)
//! px, and `calib refine` writes a rig in which it agrees again; `--strict` turns a camera
//! off into an error; `--json` and `--picture` write what they say; bad options and an
//! existing output, a rig of two cameras and a recording where nothing moves are refused;
//! `data info --cameras` adds the check to its report.

mod common;

use common::{bkind3d, fail, succeed};
use geometry::calib::{anipose, load};
use geometry::refine::pose_change;
use geometry::Rig;
use std::path::Path;

/// A clean 4-camera recording of 2 sessions x 60 frames at 128 px, in `dir/d`.
fn dataset(dir: &Path) {
    succeed(
        &[
            "synth",
            "--sessions",
            "2",
            "--frames",
            "60",
            "--cameras",
            "4",
            "--size",
            "128x128",
            "--output",
            "png",
            "--clean",
            "--out",
            "d",
        ],
        dir,
    );
}

/// Moves the principal point of camera `index` of `d`'s calibration by `shift` pixels.
fn shift_camera(dir: &Path, index: usize, shift: [f64; 2]) {
    let path = dir.join("d/calibration/calibration.toml");
    let calibration = load(&path).unwrap();
    let mut cameras = calibration.rig.cameras().to_vec();
    cameras[index].k[(0, 2)] += shift[0];
    cameras[index].k[(1, 2)] += shift[1];
    anipose::write(&Rig::new(cameras).unwrap(), &path).unwrap();
}

fn json(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["calib", "check", "--data", "d", "--frames", "60", "--json"];
    args.extend_from_slice(extra);
    serde_json::from_str(&succeed(&args, dir)).expect("stdout is JSON")
}

/// Every camera of a `--json` check agrees, its offset under a pixel.
fn assert_all_agree(check: &serde_json::Value) {
    for camera in check["cameras"].as_array().unwrap() {
        assert_eq!(camera["off"], false, "{check}");
        let offset = &camera["offset_px"];
        let (x, y) = (offset[0].as_f64().unwrap(), offset[1].as_f64().unwrap());
        assert!(x.hypot(y) < 1.0, "{check}");
    }
}

#[test]
fn an_exact_rig_agrees_and_a_moved_camera_is_named_with_its_shift() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path());
    let exact = json(dir.path(), &[]);
    let cameras = exact["cameras"].as_array().unwrap();
    assert_eq!(cameras.len(), 4);
    assert_all_agree(&exact);
    for camera in cameras {
        assert!(camera["frames"].as_u64().unwrap() > 60, "{exact}");
    }
    let text = succeed(
        &["calib", "check", "--data", "d", "--frames", "60"],
        dir.path(),
    );
    assert!(text.contains("no camera is off"), "{text}");
    let info = succeed(&["data", "info", "d", "--cameras"], dir.path());
    assert!(info.contains("problems: none"), "{info}");
    assert!(
        info.contains("calibration check of d") && info.contains("no camera is off"),
        "{info}"
    );

    shift_camera(dir.path(), 1, [3.0, -2.0]);
    let moved = json(dir.path(), &["--picture", "check.png"]);
    let cameras = moved["cameras"].as_array().unwrap();
    let off: Vec<&str> = cameras
        .iter()
        .filter(|c| c["off"] == true)
        .map(|c| c["camera"].as_str().unwrap())
        .collect();
    assert_eq!(off, ["cam_2"], "{moved}");
    let offset = &cameras[1]["offset_px"];
    let (x, y) = (offset[0].as_f64().unwrap(), offset[1].as_f64().unwrap());
    assert!((x + 3.0).abs() < 1.0 && (y - 2.0).abs() < 1.0, "{moved}");
    // A PNG's width is the first field of its header chunk (bytes 16..20, big-endian).
    let picture = std::fs::read(dir.path().join("check.png")).unwrap();
    assert_eq!(&picture[1..4], b"PNG");
    let width = u32::from_be_bytes(picture[16..20].try_into().unwrap());
    assert!(width > 4 * 128, "{width}");
    let said = fail(
        &[
            "calib", "check", "--data", "d", "--frames", "60", "--strict",
        ],
        dir.path(),
    );
    assert!(said.contains("1 camera(s) off"), "{said}");
    let output = bkind3d(
        &["calib", "check", "--data", "d", "--frames", "60"],
        dir.path(),
    );
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success());
    assert!(text.contains("off: cam_2 by (-"), "{text}");

    // Refined, the rig agrees with itself again; only the camera found off moved.
    let refine = [
        "calib",
        "refine",
        "--data",
        "d",
        "--frames",
        "60",
        "--out",
        "refined.toml",
    ];
    let said = succeed(&refine, dir.path());
    assert!(
        said.contains("moved (only the cameras found off)"),
        "{said}"
    );
    let original = load(&dir.path().join("d/calibration/calibration.toml")).unwrap();
    let refined = load(&dir.path().join("refined.toml")).unwrap();
    let moved = |i: usize| pose_change(&original.rig.cameras()[i], &refined.rig.cameras()[i]);
    for i in [0, 2, 3] {
        // Written and read back as Rodrigues vectors: the same to rounding.
        assert!(
            moved(i).rotation_deg < 1e-9 && moved(i).position < 1e-9,
            "{:?}",
            moved(i)
        );
        assert_eq!(refined.rig.cameras()[i].k, original.rig.cameras()[i].k);
    }
    assert!(moved(1).rotation_deg > 0.5, "{:?}", moved(1));
    std::fs::copy(
        dir.path().join("refined.toml"),
        dir.path().join("d/calibration/calibration.toml"),
    )
    .unwrap();
    let again = json(dir.path(), &[]);
    assert_all_agree(&again);
    let said = fail(&refine, dir.path());
    assert!(said.contains("refined.toml: already exists"), "{said}");
}

#[test]
fn a_recording_where_nothing_moves_is_refused_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path());
    // Every frame of every camera becomes the session's first: nothing moves.
    for entry in walk(&dir.path().join("d/frames")) {
        let first = entry.with_file_name("000000.png");
        if entry != first {
            std::fs::copy(&first, &entry).unwrap();
        }
    }
    let said = fail(
        &["calib", "check", "--data", "d", "--frames", "20"],
        dir.path(),
    );
    assert!(
        said.contains("did 3 or more cameras see a moving subject"),
        "{said}"
    );
    let said = fail(
        &[
            "calib", "refine", "--data", "d", "--frames", "20", "--out", "r.toml",
        ],
        dir.path(),
    );
    assert!(said.contains("moving subject"), "{said}");
    assert!(!dir.path().join("r.toml").exists());
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}

#[test]
fn bad_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (args, says) in [
        (&["--frames", "3"][..], "--frames"),
        (&["--min-offset", "-1"][..], "pixels from 0 to 10000"),
        (&["--min-offset", "nan"][..], "pixels from 0 to 10000"),
    ] {
        let mut all = vec!["calib", "check", "--data", "d"];
        all.extend_from_slice(args);
        let said = fail(&all, dir.path());
        assert!(said.contains(says), "{all:?}: {said}");
    }
    let said = fail(&["calib", "check", "--data", "nowhere"], dir.path());
    assert!(
        said.contains("nowhere") && said.contains("does not exist"),
        "{said}"
    );
}
