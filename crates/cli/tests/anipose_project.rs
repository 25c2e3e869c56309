//! The real-data path end to end: the synthetic generator's mp4 videos rearranged as an
//! Anipose project (videos named `<trial>-<cam>.mp4` under `videos-raw/`, the calibration
//! in `calibration/`, an anipose `config.toml` without bkind3d's own section, so the scene
//! is derived), then `data info`, `train`, `predict` and `evaluate --run` through the binary.

mod common;

use common::{bkind3d, succeed};
use std::path::Path;

/// Moves the synthetic dataset's videos, calibration, ground truth and split into an
/// Anipose project layout at `project`.
fn make_project(synth: &Path, project: &Path) {
    let videos = project.join("videos-raw");
    std::fs::create_dir_all(&videos).unwrap();
    for session in std::fs::read_dir(synth.join("videos-raw")).unwrap() {
        let session = session.unwrap().path();
        let name = session.file_name().unwrap().to_str().unwrap().to_string();
        for video in std::fs::read_dir(&session).unwrap() {
            let video = video.unwrap().path();
            let camera = video.file_stem().unwrap().to_str().unwrap();
            std::fs::copy(&video, videos.join(format!("{name}-{camera}.mp4"))).unwrap();
        }
    }
    std::fs::create_dir_all(project.join("calibration")).unwrap();
    std::fs::copy(
        synth.join("calibration/calibration.toml"),
        project.join("calibration/calibration.toml"),
    )
    .unwrap();
    std::fs::create_dir_all(project.join("ground-truth")).unwrap();
    for truth in std::fs::read_dir(synth.join("ground-truth")).unwrap() {
        let truth = truth.unwrap().path();
        std::fs::copy(
            &truth,
            project
                .join("ground-truth")
                .join(truth.file_name().unwrap()),
        )
        .unwrap();
    }
    std::fs::copy(synth.join("split.toml"), project.join("split.toml")).unwrap();
    std::fs::write(
        project.join("config.toml"),
        // The cube the cameras alone suggest misses part of the rat (data info says so): the
        // project states the arena's, as a user who looked at `data info --picture` would.
        "project = \"rig\"\nvideo_extension = \"mp4\"\n\n[triangulation]\ncam_regex = \"-(cam_[0-9]+)$\"\n\n[bkind3d]\ncube_centre = [0.0, 0.0, 250.0]\ncube_side = 1000.0\n",
    )
    .unwrap();
}

#[test]
fn anipose_project_trains_predicts_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(
        &[
            "synth",
            "--sessions",
            "2",
            "--frames",
            "24",
            "--cameras",
            "3",
            "--size",
            "64x64",
            "--output",
            "mp4",
            "--out",
            "synth",
        ],
        root,
    );
    let project = root.join("project");
    make_project(&root.join("synth"), &project);

    let info = succeed(&["data", "info", "project", "--strict"], root);
    assert!(info.contains("anipose"), "layout not detected:\n{info}");
    for camera in ["cam_1", "cam_2", "cam_3"] {
        assert!(info.contains(camera), "camera {camera} missing:\n{info}");
    }

    let wrong = bkind3d(&["data", "info", "project", "--layout", "rat7m"], root);
    assert!(!wrong.status.success(), "a project read as Rat7M must fail");

    succeed(
        &[
            "train", "--data", "project", "--layout", "anipose", "--preset", "smoke", "--device",
            "cpu", "--out", "run",
        ],
        root,
    );
    let config = std::fs::read_to_string(root.join("run/config.toml")).unwrap();
    assert!(
        config.contains("layout = \"anipose\""),
        "the run keeps how its data was opened:\n{config}"
    );
    let log = std::fs::read_to_string(root.join("run/metrics.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 12, "every step logged");

    succeed(
        &[
            "predict",
            "--run",
            "run",
            "--cameras",
            "cam_1,cam_3",
            "--device",
            "cpu",
            "--out",
            "two-views",
        ],
        root,
    );
    let two_views = root.join("two-views");
    assert!(two_views.join("skeleton.toml").exists());
    let sessions: Vec<_> = std::fs::read_dir(&two_views)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "csv"))
        .collect();
    assert_eq!(sessions.len(), 2, "one pose-3d CSV per session");
    let csv = std::fs::read_to_string(sessions[0].path()).unwrap();
    assert_eq!(csv.lines().count(), 25, "header + 24 frames");
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .starts_with("kp00_x,kp00_y,kp00_z,kp00_error"));

    let table = succeed(
        &[
            "evaluate", "--run", "run", "--data", "project", "--device", "cpu", "--json",
        ],
        root,
    );
    let report: serde_json::Value = serde_json::from_str(&table).expect("JSON report");
    assert_eq!(report["test"]["used_frames"], 24);
    let rows = report["rows"].as_array().unwrap();
    assert!(rows.iter().any(|r| r["name"] == "centroid baseline"));
}

#[test]
fn a_calibration_camera_without_video_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(
        &[
            "synth",
            "--sessions",
            "2",
            "--frames",
            "6",
            "--cameras",
            "2",
            "--size",
            "32x32",
            "--output",
            "mp4",
            "--out",
            "synth",
        ],
        root,
    );
    let project = root.join("project");
    make_project(&root.join("synth"), &project);
    let missing = project.join("videos-raw/s01-d1-cam_2.mp4");
    std::fs::remove_file(&missing).unwrap();
    let output = bkind3d(
        &[
            "train", "--data", "project", "--preset", "smoke", "--device", "cpu", "--out", "run",
        ],
        root,
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("cam_2"), "{stderr}");
    assert!(!root.join("run/final.json").exists());
}
