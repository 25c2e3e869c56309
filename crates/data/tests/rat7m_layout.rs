//! Rat7M: `mocap-sX-dY.mat` written in MATLAB v5 with the dataset's struct names, video
//! chunks `sX-dY-cameraN-START.mp4` encoded from synthetic renders. Pins camera matching by
//! name, the per-camera frame maps, chunk concatenation, ground truth with NaNs, the subject
//! split and frame subsampling, and errors for incomplete files.

mod common;

use common::matv5::{write_mat, MatValue};
use common::{encode, synth};
use data::video::{probe, FrameReader};
use data::{Dataset, Layout, OpenOptions};
use geometry::Rig;
use image::RgbImage;
use std::path::{Path, PathBuf};

const SAMPLES: usize = 30;
const CHUNK: usize = 12;
const MARKERS: [&str; 20] = [
    "HeadF",
    "HeadB",
    "HeadL",
    "SpineF",
    "SpineM",
    "SpineL",
    "HipL",
    "HipR",
    "ElbowL",
    "ArmL",
    "ShoulderL",
    "ShoulderR",
    "ElbowR",
    "ArmR",
    "KneeR",
    "KneeL",
    "ShinL",
    "ShinR",
    "Offset1",
    "Offset2",
];

fn decode_all(path: &Path) -> Vec<RgbImage> {
    FrameReader::open(&probe(path).unwrap(), 0, None)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

/// Marker `m` at sample `i`; NaN for marker 3 at sample 7.
fn marker(m: usize, i: usize) -> [f64; 3] {
    if (m, i) == (3, 7) {
        [f64::NAN; 3]
    } else {
        [10.0 * i as f64 + m as f64, m as f64, -(i as f64)]
    }
}

/// The video frame of mocap sample `i` in camera `c` (0-based): camera 2 runs one frame
/// late, camera 3 lost sample 5; sample 29 of camera 2 lies beyond its 30 frames.
fn frame_of(c: usize, i: usize) -> f64 {
    match c {
        2 => i as f64 + 1.0,
        3 if i == 5 => f64::NAN,
        _ => i as f64,
    }
}

fn camera_struct(camera: &geometry::Camera, c: usize) -> MatValue {
    let rows = |m: &geometry::nalgebra::Matrix3<f64>| -> Vec<Vec<f64>> {
        (0..3)
            .map(|r| (0..3).map(|j| m[(j, r)]).collect())
            .collect()
    };
    let d = camera.distortion.coefficients();
    MatValue::Struct(vec![
        ("IntrinsicMatrix".into(), MatValue::matrix(&rows(&camera.k))),
        ("rotationMatrix".into(), MatValue::matrix(&rows(&camera.r))),
        (
            "translationVector".into(),
            MatValue::row(camera.t.as_slice()),
        ),
        ("RadialDistortion".into(), MatValue::row(&[d[0], d[1]])),
        ("TangentialDistortion".into(), MatValue::row(&[d[2], d[3]])),
        (
            "frame".into(),
            MatValue::Double {
                dims: vec![SAMPLES, 1],
                data: (0..SAMPLES).map(|i| frame_of(c, i)).collect(),
            },
        ),
    ])
}

fn write_mocap(path: &Path, rig: &Rig, with_mocap: bool) {
    // Camera2 first: cameras are matched by name, never by field order.
    let order = [1usize, 0, 2];
    let cameras = MatValue::Struct(
        order
            .iter()
            .map(|&i| {
                (
                    format!("Camera{}", i + 1),
                    camera_struct(&rig.cameras()[i], i + 1),
                )
            })
            .collect(),
    );
    let markers = MARKERS
        .iter()
        .enumerate()
        .map(|(m, name)| {
            let data = (0..3)
                .flat_map(|j| (0..SAMPLES).map(move |i| marker(m, i)[j]))
                .collect();
            (
                name.to_string(),
                MatValue::Double {
                    dims: vec![SAMPLES, 3],
                    data,
                },
            )
        })
        .collect();
    let mut variables = vec![("cameras", cameras)];
    if with_mocap {
        variables.push(("mocap", MatValue::Struct(markers)));
    }
    write_mat(path, &variables);
}

/// Rat7M root with days `s1-d1` (chunked videos) and `s5-d1` (one chunk per camera).
/// Returns the root, the rig and the frames of s1-d1 per camera, decoded chunk by chunk.
fn rat7m(dir: &Path) -> (PathBuf, Rig, Vec<Vec<RgbImage>>) {
    let source = dir.join("synth");
    synth(&source, SAMPLES, false, true);
    let rig = geometry::calib::anipose::read(&source.join("calibration/calibration.toml")).unwrap();
    let root = dir.join("rat7m");
    let videos = root.join("video_sequences");
    std::fs::create_dir_all(&root).unwrap();
    let mut s1 = Vec::new();
    for (day, session, chunk) in [("s1-d1", "s01-d1", CHUNK), ("s5-d1", "s02-d1", SAMPLES)] {
        write_mocap(&root.join(format!("mocap-{day}.mat")), &rig, true);
        for c in 1..=3 {
            let frames = decode_all(&source.join(format!("videos-raw/{session}/cam_{c}.mp4")));
            let mut decoded = Vec::new();
            for start in (0..SAMPLES).step_by(chunk) {
                let end = (start + chunk).min(SAMPLES);
                let path = videos.join(format!("{day}-camera{c}-{start}.mp4"));
                encode(&path, &frames[start..end], 30.0);
                decoded.extend(decode_all(&path));
            }
            if day == "s1-d1" {
                s1.push(decoded);
            }
        }
    }
    (root, rig, s1)
}

#[test]
fn sessions_follow_the_frame_maps_across_chunks_with_ground_truth_and_split() {
    let dir = tempfile::tempdir().unwrap();
    let (root, rig, frames) = rat7m(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    assert_eq!(dataset.layout, Layout::Rat7m);
    let split = dataset.split.clone().unwrap();
    assert_eq!(
        (split.train, split.test),
        (vec!["s1-d1".to_string()], vec!["s5-d1".to_string()])
    );
    let session = dataset.session("s1-d1").unwrap();
    assert_eq!(session.rig.names(), ["Camera1", "Camera2", "Camera3"]);
    for (got, want) in session.rig.cameras().iter().zip(rig.cameras()) {
        assert_eq!(
            (got.k, got.r, got.t, got.size),
            (want.k, want.r, want.t, want.size)
        );
    }
    let kept: Vec<usize> = (0..SAMPLES).filter(|&i| i != 5 && i != 29).collect();
    assert_eq!(session.frame_count, kept.len());
    assert!(dataset
        .warnings
        .iter()
        .any(|w| w.contains("mocap-s1-d1.mat") && w.contains("2 of 30")));
    for (t, &i) in kept.iter().enumerate().rev() {
        for (view, camera) in (1..=3).enumerate() {
            let video_frame = frame_of(camera, i) as usize;
            let got = session.load_frame(view, t).unwrap();
            assert!(
                got == frames[view][video_frame],
                "frame {t} view {view}: video frame {video_frame}"
            );
        }
    }
    let truth = session.ground_truth().unwrap().unwrap();
    assert_eq!(truth.joint_names, MARKERS);
    assert_eq!(truth.frames, (0..kept.len()).collect::<Vec<_>>());
    for (t, &i) in kept.iter().enumerate() {
        for m in 0..20 {
            let (got, want) = (truth.positions[t * 20 + m], marker(m, i));
            assert!(got
                .iter()
                .zip(want)
                .all(|(a, b)| a == &b || (a.is_nan() && b.is_nan())));
        }
    }
    assert_eq!(
        dataset.scene.units,
        Some(geometry::units::LengthUnit::Millimetre)
    );
    assert!((dataset.scene.fps - 30.0).abs() < 1e-9);

    let every_third = Dataset::open_with(
        &root,
        &OpenOptions {
            rat7m_frame_step: 3,
            test_subjects: Some(vec![]),
            ..OpenOptions::default()
        },
    )
    .unwrap();
    let sub = every_third.session("s1-d1").unwrap();
    assert_eq!(sub.frame_count, 10);
    let truth = sub.ground_truth().unwrap().unwrap();
    assert_eq!(truth.positions[4 * 20], marker(0, 12));
    assert!(sub.load_frame(0, 4).unwrap() == frames[0][12]);
    assert!(every_third.split.unwrap().test.is_empty());
}

#[test]
fn incomplete_recordings_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (root, rig, _) = rat7m(dir.path());
    let error = |root: &Path| Dataset::open(root).unwrap_err().to_string();

    let middle = root.join("video_sequences/s1-d1-camera2-12.mp4");
    std::fs::rename(&middle, dir.path().join("aside.mp4")).unwrap();
    let e = error(&root);
    assert!(
        e.contains("s1-d1-camera2-24.mp4") && e.contains("end at frame 12"),
        "{e}"
    );
    std::fs::rename(dir.path().join("aside.mp4"), &middle).unwrap();

    for start in [0, 12, 24] {
        let chunk = root.join(format!("video_sequences/s1-d1-camera3-{start}.mp4"));
        std::fs::remove_file(chunk).unwrap();
    }
    let e = error(&root);
    assert!(
        e.contains("mocap-s1-d1.mat") && e.contains("Camera3"),
        "{e}"
    );

    write_mocap(&root.join("mocap-s1-d1.mat"), &rig, false);
    let e = error(&root);
    assert!(
        e.contains("mocap-s1-d1.mat") && e.contains("`mocap`"),
        "{e}"
    );
}

#[test]
fn a_pairs_second_frame_is_read_on_the_videos_clock_whatever_the_subsampling_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (root, _, frames) = rat7m(dir.path());
    let every_third = Dataset::open_with(
        &root,
        &OpenOptions {
            rat7m_frame_step: 3,
            test_subjects: Some(vec![]),
            ..OpenOptions::default()
        },
    )
    .unwrap();
    let session = every_third.session("s1-d1").unwrap();
    // The paper's gap for Rat7M is 80 frames of 120 Hz video (0.67 s); on this fixture's
    // 30 Hz clock a 0.1 s gap is 3 frames, which the every-third subsampling would otherwise
    // turn into 3 kept samples (9 frames).
    let gap = (0.1 * every_third.scene.fps).round() as usize;
    assert_eq!(gap, 3);
    // Every third mocap sample is kept (none of 0, 3, .., 27 lacks a frame).
    let mut checked = 0;
    for t in 0..session.frame_count {
        let sample = 3 * t;
        for (view, camera) in (1..=3).enumerate() {
            let video_frame = frame_of(camera, sample) as usize + gap;
            if video_frame >= frames[view].len() {
                continue;
            }
            let got = session.load_frame_after(view, t, gap).unwrap();
            assert!(
                got == frames[view][video_frame],
                "pair {t} view {view}: video frame {video_frame}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked}");
    // Past the end of a camera's video there is no partner.
    let last = session.frame_count - 1;
    assert!(!session.has_frame_after(last, 40));
    assert!(session.load_frame_after(0, last, 40).is_err());
    assert!(session.has_frame_after(0, gap));
}
