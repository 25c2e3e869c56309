//! Anipose projects and the synthetic layout: the same sessions, cameras, frames and ground
//! truth whichever frame source is read; nested sessions with the calibration in a parent
//! folder; cropped cameras; common range of videos of different lengths; clear errors.

mod common;

use common::{encode, mean_abs_diff, synth};
use data::video::{probe, FrameReader};
use data::{Dataset, Layout, OpenOptions};
use geometry::calib::anipose;
use geometry::nalgebra::Vector3;
use geometry::Rig;
use image::RgbImage;
use std::path::{Path, PathBuf};

const FRAMES: usize = 30;

fn open(root: &Path, layout: Layout) -> Result<Dataset, data::DataError> {
    Dataset::open_with(
        root,
        &OpenOptions {
            layout,
            ..OpenOptions::default()
        },
    )
}

fn decode_all(path: &Path) -> Vec<RgbImage> {
    FrameReader::open(&probe(path).unwrap(), 0, None)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn datasets_can_be_shared_between_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Dataset>();
}

#[test]
fn png_frames_and_videos_of_a_synthetic_dataset_load_alike() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("synth");
    synth(&root, FRAMES, true, true);
    let frames = open(&root, Layout::Auto).unwrap();
    let videos = open(&root, Layout::Anipose).unwrap();
    assert_eq!(
        (frames.layout, videos.layout),
        (Layout::Synthetic, Layout::Anipose)
    );
    assert_eq!(frames.rig, videos.rig);
    assert_eq!(
        frames.scene, videos.scene,
        "the [bkind3d] section is read by both"
    );
    assert_eq!(frames.split, videos.split);
    assert!(videos.warnings.is_empty(), "{:?}", videos.warnings);
    assert_eq!(frames.sessions.len(), 2);
    for (f, v) in frames.sessions.iter().zip(&videos.sessions) {
        assert_eq!((&f.name, f.frame_count), (&v.name, v.frame_count));
        assert_eq!(f.ground_truth().unwrap(), v.ground_truth().unwrap());
        assert_eq!(f.rig, v.rig);
        assert!(!f.is_video() && v.is_video());
        for t in [0, 13, FRAMES - 1] {
            for view in 0..3 {
                let (a, b) = (
                    f.load_frame(view, t).unwrap(),
                    v.load_frame(view, t).unwrap(),
                );
                assert!(
                    mean_abs_diff(&a, &b) < 3.0,
                    "{} view {view} frame {t}",
                    f.name
                );
            }
        }
        let set = v.load_frame_set(13).unwrap();
        assert!(set.len() == 3 && set[2] == v.load_frame(2, 13).unwrap());
        assert!(v.load_frame(0, FRAMES).is_err() && v.load_frame(3, 0).is_err());
    }
    // Videos only: still the synthetic layout, frames from the videos.
    std::fs::remove_dir_all(root.join("frames")).unwrap();
    let only_videos = Dataset::open(&root).unwrap();
    assert_eq!(only_videos.layout, Layout::Synthetic);
    assert_eq!(only_videos.sessions, videos.sessions);
    // Resized delivery: frames and cameras follow.
    let small = Dataset::open_with(
        &root,
        &OpenOptions {
            size: Some([32, 48]),
            ..OpenOptions::default()
        },
    )
    .unwrap();
    assert_eq!(small.rig, videos.rig.resized(32, 48));
    assert_eq!(
        small.sessions[1].load_frame(2, 7).unwrap().dimensions(),
        (32, 48)
    );
}

/// `project/day1/{calibration,videos-raw}` (trial `walk`) and
/// `project/day2/session7/videos-raw` (trial `run`) calibrated by `project/calibration`
/// (the same rig moved 1 unit along z); camera `2`'s videos are cropped to `[8, 4, 48, 56]`.
/// Returns the project, day1's rig and the uncropped frames of session `walk`.
fn project(dir: &Path) -> (PathBuf, Rig, Vec<Vec<RgbImage>>) {
    let root = dir.join("synth");
    synth(&root, FRAMES, false, true);
    let project = dir.join("project");
    std::fs::create_dir_all(&project).unwrap();
    std::fs::write(
        project.join("config.toml"),
        "nesting = 1\nvideo_extension = 'mp4'\n\n[triangulation]\ncam_regex = '-cam([0-9]+)$'\n\n[cameras.2]\noffset = [8, 4, 48, 56]\n",
    )
    .unwrap();
    let synth_rig = anipose::read(&root.join("calibration/calibration.toml")).unwrap();
    let renamed = |shift: f64| {
        let cameras = synth_rig.cameras().iter().enumerate().map(|(i, c)| {
            let mut c = c.clone();
            c.name = (i + 1).to_string();
            c.t += c.r * Vector3::new(0.0, 0.0, -shift);
            c
        });
        Rig::new(cameras.collect()).unwrap()
    };
    for (folder, moved) in [
        (project.join("day1/calibration"), 0.0),
        (project.join("calibration"), 1.0),
    ] {
        std::fs::create_dir_all(&folder).unwrap();
        anipose::write(&renamed(moved), &folder.join("calibration.toml")).unwrap();
    }
    let rig = anipose::read(&project.join("day1/calibration/calibration.toml")).unwrap();
    let mut walk = Vec::new();
    for (session, folder, trial) in [
        ("s01-d1", "day1/videos-raw", "walk"),
        ("s02-d1", "day2/session7/videos-raw", "run"),
    ] {
        for cam in 0..3 {
            let frames =
                decode_all(&root.join(format!("videos-raw/{session}/cam_{}.mp4", cam + 1)));
            let target = project
                .join(folder)
                .join(format!("{trial}-cam{}.mp4", cam + 1));
            if cam == 1 {
                let cropped: Vec<RgbImage> = frames
                    .iter()
                    .map(|f| image::imageops::crop_imm(f, 8, 4, 48, 56).to_image())
                    .collect();
                encode(&target, &cropped, 30.0);
            } else {
                std::fs::create_dir_all(target.parent().unwrap()).unwrap();
                std::fs::copy(
                    root.join(format!("videos-raw/{session}/cam_{}.mp4", cam + 1)),
                    &target,
                )
                .unwrap();
            }
            if trial == "walk" {
                walk.push(frames);
            }
        }
    }
    (project, rig, walk)
}

#[test]
fn nested_sessions_find_the_nearest_calibration_and_cropped_cameras_match_the_videos() {
    let dir = tempfile::tempdir().unwrap();
    let (root, rig, walk) = project(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    assert_eq!(dataset.layout, Layout::Anipose);
    let names: Vec<&str> = dataset.sessions.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["day1/walk", "day2/session7/run"]);
    let day1 = &dataset.sessions[0];
    assert_eq!(day1.rig.names(), ["1", "2", "3"]);
    assert_eq!(day1.rig.get("1"), rig.get("1"));
    let cropped = day1.rig.get("2").unwrap();
    let full = rig.get("2").unwrap();
    assert_eq!(cropped.size, [48, 56]);
    assert!((cropped.k[(0, 2)] - (full.k[(0, 2)] - 8.0)).abs() < 1e-12);
    assert!((cropped.k[(1, 2)] - (full.k[(1, 2)] - 4.0)).abs() < 1e-12);
    assert_eq!(day1.frame_count, FRAMES);
    assert!(!day1.truth.is_present());
    for t in [0, 11, FRAMES - 1] {
        let crop = image::imageops::crop_imm(&walk[1][t], 8, 4, 48, 56).to_image();
        assert!(mean_abs_diff(&day1.load_frame(1, t).unwrap(), &crop) < 3.0);
        assert!(
            day1.load_frame(0, t).unwrap() == walk[0][t],
            "copied video, same decode"
        );
    }
    let day2 = &dataset.sessions[1];
    let moved = day2.rig.get("1").unwrap().centre() - rig.get("1").unwrap().centre();
    assert!(
        (moved - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9,
        "project-level calibration"
    );
    assert!(dataset
        .warnings
        .iter()
        .any(|w| w.contains("different calibrations")));
    assert_eq!(dataset.rig, day1.rig);
    let scene = &dataset.scene;
    assert!((scene.fps - 30.0).abs() < 1e-9 && scene.frame_gap_s == 0.25);
    assert_eq!(scene.frame_gap_frames(), 8);
    assert!(scene.cube_side > 0.0 && scene.cube_centre.iter().all(|c| c.is_finite()));
}

#[test]
fn videos_of_different_lengths_are_cut_to_their_common_range_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (root, _, walk) = project(dir.path());
    encode(
        &root.join("day1/videos-raw/walk-cam3.mp4"),
        &walk[2][..20],
        30.0,
    );
    let dataset = Dataset::open(&root).unwrap();
    assert_eq!(dataset.sessions[0].frame_count, 20);
    assert_eq!(dataset.sessions[1].frame_count, FRAMES);
    let warning = dataset
        .warnings
        .iter()
        .find(|w| w.contains("different lengths"))
        .unwrap();
    assert!(
        warning.contains("day1/walk") && warning.contains("3: 20"),
        "{warning}"
    );
    assert!(dataset.sessions[0].load_frame(0, 20).is_err());

    let mut seen = Vec::new();
    let info = data::info::inspect_with(&root, &OpenOptions::default(), &mut |done, total| {
        seen.push((done, total))
    });
    // Every video file of the two sessions of three cameras decoded, counted one by one.
    let counted: Vec<(usize, usize)> = (0..=6).map(|done| (done, 6)).collect();
    assert_eq!(seen, counted);
    assert!(!info.is_clean());
    let walk = &info.sessions[0];
    let recorded: Vec<usize> = walk.cameras.iter().map(|c| c.recorded_frames).collect();
    assert_eq!(recorded, [FRAMES, FRAMES, 20]);
    assert_eq!(
        (walk.cameras[1].size, walk.cameras[1].fps),
        ([48, 56], Some(30.0))
    );
    let text = info.to_string();
    assert!(
        text.contains("day1/walk: 20 frames, 3 cameras, no ground truth"),
        "{text}"
    );
    assert!(
        text.contains("problems (2)") && text.contains("different lengths"),
        "{text}"
    );
    let unreadable = data::info::inspect(&dir.path().join("nowhere"), &OpenOptions::default());
    assert!(unreadable.layout.is_none() && unreadable.problems[0].contains("nowhere"));
}

#[test]
fn missing_extra_or_broken_files_are_errors_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let (root, _, _) = project(dir.path());
    let raw = root.join("day1/videos-raw");
    let error = |root: &Path| Dataset::open(root).unwrap_err().to_string();

    std::fs::rename(raw.join("walk-cam3.mp4"), dir.path().join("aside.mp4")).unwrap();
    let e = error(&root);
    assert!(
        e.contains("day1/calibration/calibration.toml") && e.contains("camera 3"),
        "{e}"
    );
    let info = data::info::inspect(&root, &OpenOptions::default());
    assert_eq!(
        info.sessions.len(),
        1,
        "the readable session is still reported"
    );
    assert!(info
        .problems
        .iter()
        .any(|p| p.contains("day1/walk left out") && p.contains("camera 3")));
    std::fs::rename(dir.path().join("aside.mp4"), raw.join("walk-cam3.mp4")).unwrap();

    std::fs::copy(raw.join("walk-cam1.mp4"), raw.join("walk-cam9.mp4")).unwrap();
    let e = error(&root);
    assert!(e.contains("walk-cam9.mp4") && e.contains("camera 9"), "{e}");
    std::fs::remove_file(raw.join("walk-cam9.mp4")).unwrap();

    let bytes = std::fs::read(raw.join("walk-cam1.mp4")).unwrap();
    std::fs::write(raw.join("walk-cam1.mp4"), &bytes[..bytes.len() / 2]).unwrap();
    let e = error(&root);
    assert!(e.contains("walk-cam1.mp4"), "{e}");
    std::fs::write(raw.join("walk-cam1.mp4"), &bytes).unwrap();
    assert!(Dataset::open(&root).is_ok());

    std::fs::remove_dir_all(root.join("calibration")).unwrap();
    let e = error(&root);
    assert!(
        e.contains("session7/videos-raw") && e.contains("calibration.toml"),
        "{e}"
    );
}

#[test]
fn ground_truth_follows_the_common_range_and_info_lists_sessions_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("synth");
    synth(&root, FRAMES, false, true);
    let full = Dataset::open(&root).unwrap();
    let cam_2 = root.join("videos-raw/s01-d1/cam_2.mp4");
    let short: Vec<RgbImage> = decode_all(&cam_2).into_iter().take(20).collect();
    encode(&cam_2, &short, 30.0);
    let cut = Dataset::open(&root).unwrap();
    let (truth, before) = (
        cut.sessions[0].ground_truth().unwrap().unwrap(),
        full.sessions[0].ground_truth().unwrap().unwrap(),
    );
    assert_eq!(truth.frames, (0..20).collect::<Vec<_>>());
    let joints = truth.joint_names.len();
    assert_eq!(truth.positions[..], before.positions[..20 * joints]);
    assert!(
        cut.warnings.iter().all(|w| !w.contains("ground truth")),
        "opening reads no ground truth"
    );
    let warned = data::info::inspect(&root, &OpenOptions::default());
    assert!(warned
        .warnings()
        .iter()
        .any(|w| w.contains("s01-d1.csv") && w.contains("cut")));

    std::fs::remove_file(root.join("videos-raw/s02-d1/cam_3.mp4")).unwrap();
    assert!(Dataset::open(&root).is_err());
    let info = data::info::inspect(&root, &OpenOptions::default());
    assert_eq!(info.layout, Some(Layout::Synthetic));
    assert_eq!(info.sessions.len(), 1);
    let problems = info.problems.join("\n");
    assert!(
        problems.contains("session s02-d1 left out") && problems.contains("cam_3"),
        "{problems}"
    );
    assert!(
        problems.contains("split.toml: session s02-d1 left out of the split"),
        "{problems}"
    );
}
