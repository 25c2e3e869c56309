//! End-to-end checks of the synthetic benchmark: written calibration and ground truth agree
//! with the rendered pixels, output is deterministic, bad input leaves nothing behind.

use data::dataset::Dataset;
use geometry::nalgebra::Point3;
use std::path::Path;
use synth::{Generator, SynthConfig};

fn small_config(preset: &str, frames: usize, size: [u32; 2]) -> SynthConfig {
    SynthConfig {
        skeleton: preset.into(),
        sessions: 2,
        frames: Some(frames),
        size,
        distortion: true,
        ..SynthConfig::default()
    }
}

fn no_progress(_: u64, _: u64) {}

#[test]
fn projected_ground_truth_lands_inside_the_rendered_silhouette() {
    for (preset, size) in [("rodent", [96u32, 80u32]), ("human", [80, 96])] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("ds");
        let generator = Generator::new(&small_config(preset, 150, size)).unwrap();
        generator.write(&out, false, &no_progress).unwrap();
        let dataset = Dataset::open(&out).unwrap();
        let session = &dataset.sessions[0];
        let truth = session.ground_truth().unwrap().unwrap();
        let recording = generator.recording(0);
        let (mut visible, mut inside) = (0usize, 0usize);
        for t in (0..150).step_by(2) {
            let views = generator.render_views(&recording, t);
            if t == 10 {
                assert_eq!(
                    session.load_frame(1, t).unwrap(),
                    views[1].image,
                    "PNG on disk is the rendered frame"
                );
            }
            let row = truth.frames.iter().position(|&f| f == t).unwrap();
            for (camera, view) in dataset.rig.cameras().iter().zip(&views) {
                for p in truth.pose(row) {
                    let Some(px) = camera.project(&Point3::new(p[0], p[1], p[2])) else {
                        continue;
                    };
                    let (x, y) = (px.x.round(), px.y.round());
                    if x < 0.0 || y < 0.0 || x >= size[0] as f64 || y >= size[1] as f64 {
                        continue;
                    }
                    visible += 1;
                    inside +=
                        usize::from(view.coverage[y as usize * size[0] as usize + x as usize] > 0);
                }
            }
        }
        let fraction = inside as f64 / visible as f64;
        println!(
            "{preset}: {inside} of {visible} visible joints inside the silhouette ({:.2} %)",
            100.0 * fraction
        );
        assert!(visible > 1000, "{preset}: only {visible} visible joints");
        assert!(
            fraction >= 0.99,
            "{preset}: {inside} of {visible} joints inside the silhouette"
        );
    }
}

fn files_under(root: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.push((
                    path.strip_prefix(root).unwrap().display().to_string(),
                    std::fs::read(&path).unwrap(),
                ));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn same_seed_gives_byte_identical_datasets() {
    let dir = tempfile::tempdir().unwrap();
    let config = small_config("rodent", 6, [48, 40]);
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    synth::generate(&config, &a, false, &no_progress).unwrap();
    synth::generate(&config, &b, false, &no_progress).unwrap();
    synth::generate(&SynthConfig { seed: 1, ..config }, &c, false, &no_progress).unwrap();
    let (fa, fb, fc) = (files_under(&a), files_under(&b), files_under(&c));
    assert!(fa.len() > 2 * 4 * 6);
    assert!(fa == fb, "same seed, different files");
    assert!(fa != fc, "another seed gives the same files");
    for expected in [
        "calibration/calibration.toml",
        "config.toml",
        "split.toml",
        "skeleton.toml",
        "README.md",
        "contact-sheet.png",
        "ground-truth/s01-d1.csv",
        "frames/s02-d1/cam_4/000005.png",
    ] {
        assert!(
            fa.iter().any(|(name, _)| name == expected),
            "missing {expected}"
        );
    }
}

#[test]
fn bad_input_gives_clear_errors_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let base = small_config("rodent", 4, [32, 32]);
    let error = |config: SynthConfig, out: &Path| {
        synth::generate(&config, out, false, &no_progress)
            .unwrap_err()
            .to_string()
    };
    assert!(error(
        SynthConfig {
            skeleton: "zebra".into(),
            ..base.clone()
        },
        &out
    )
    .contains("unknown skeleton `zebra`"));
    assert!(error(
        SynthConfig {
            cameras: 0,
            ..base.clone()
        },
        &out
    )
    .contains("at least 2 cameras"));
    assert!(error(
        SynthConfig {
            size: [0, 32],
            ..base.clone()
        },
        &out
    )
    .contains("size"));
    let cyclic = dir.path().join("cyclic.toml");
    let rodent = synth::skeleton::BUILTIN[0].1.replace(
        "parent = \"spine_front\"\noffset = [40.0",
        "parent = \"head\"\noffset = [40.0",
    );
    std::fs::write(&cyclic, rodent).unwrap();
    let message = error(
        SynthConfig {
            skeleton: cyclic.display().to_string(),
            ..base.clone()
        },
        &out,
    );
    assert!(
        message.contains("cycle") && message.contains("cyclic.toml"),
        "{message}"
    );
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let message = error(base.clone(), &blocker.join("ds"));
    assert!(message.contains("a-file"), "{message}");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names.len(),
        2,
        "only the test's own files remain: {names:?}"
    );
    synth::generate(&base, &out, false, &no_progress).unwrap();
    assert!(error(base.clone(), &out).contains("already exists"));
}

#[test]
fn dataset_open_names_the_session_and_camera_that_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    synth::generate(
        &small_config("rodent", 5, [32, 32]),
        &out,
        false,
        &no_progress,
    )
    .unwrap();
    let dataset = Dataset::open(&out).unwrap();
    assert_eq!(dataset.rig.len(), 4);
    assert_eq!(dataset.sessions.len(), 2);
    assert_eq!(dataset.sessions[0].frame_count, 5);
    assert_eq!(
        dataset.split.as_ref().unwrap().test,
        vec!["s02-d1".to_string()]
    );
    assert_eq!(dataset.scene.cube_side, 1000.0);
    assert_eq!(dataset.scene.cube_centre, [0.0, 0.0, 120.0]);
    assert_eq!(dataset.sessions[1].load_frame_set(4).unwrap().len(), 4);
    assert!(dataset.sessions[1].load_frame(0, 5).is_err());
    std::fs::remove_file(out.join("frames/s02-d1/cam_3/000004.png")).unwrap();
    let message = Dataset::open(&out).unwrap_err().to_string();
    assert!(
        message.contains("s02-d1") && message.contains("cam_3") && message.contains("4 frames"),
        "{message}"
    );
    std::fs::remove_dir_all(out.join("frames/s02-d1/cam_3")).unwrap();
    let message = Dataset::open(&out).unwrap_err().to_string();
    assert!(
        message.contains("s02-d1") && message.contains("cam_3"),
        "{message}"
    );
    std::fs::remove_file(out.join("config.toml")).unwrap();
    assert!(Dataset::open(&out)
        .unwrap_err()
        .to_string()
        .contains("config.toml"));
}

#[test]
fn video_output_is_written_with_ffmpeg_or_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let config = SynthConfig {
        png: false,
        video: true,
        ..small_config("rodent", 8, [48, 32])
    };
    if data::video::ffmpeg_available() {
        synth::generate(&config, &out, false, &no_progress).unwrap();
        for camera in ["cam_1", "cam_4"] {
            let video = out.join(format!("videos-raw/s02-d1/{camera}.mp4"));
            let bytes = std::fs::read(&video).unwrap();
            assert!(
                bytes.len() > 500 && &bytes[4..8] == b"ftyp",
                "{} is not an mp4",
                video.display()
            );
        }
        assert!(!out.join("frames").exists());
    } else {
        let message = synth::generate(&config, &out, false, &no_progress)
            .unwrap_err()
            .to_string();
        assert!(message.contains("ffmpeg"), "{message}");
        assert!(!out.exists());
    }
}

#[test]
fn train_and_test_sessions_come_from_the_split_or_all_train_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let config = SynthConfig {
        sessions: 3,
        test_sessions: Some(1),
        ..small_config("rodent", 2, [16, 16])
    };
    synth::generate(&config, &out, false, &no_progress).unwrap();
    let dataset = Dataset::open(&out).unwrap();
    assert_eq!(dataset.train_indices(), vec![0, 1]);
    assert_eq!(dataset.test_indices(), vec![2]);
    assert_eq!(
        dataset.session_names(&dataset.train_indices()),
        ["s01-d1", "s02-d1"]
    );
    let train: Vec<&str> = dataset
        .train_sessions()
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(train, ["s01-d1", "s02-d1"]);
    assert_eq!(dataset.test_sessions()[0].name, "s03-d1");
    std::fs::remove_file(out.join(data::project::SPLIT)).unwrap();
    let unsplit = Dataset::open(&out).unwrap();
    assert_eq!(unsplit.split, None);
    assert_eq!(unsplit.train_indices(), vec![0, 1, 2]);
    assert!(unsplit.test_indices().is_empty() && unsplit.test_sessions().is_empty());
}
