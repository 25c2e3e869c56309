//! Human3.6M (h36m-fetch layout): `annot.h5` written with HDF5 under h36m-fetch's keys, JPEG
//! image sequences of synthetic renders, per-subject `calibration.toml`. Pins frame
//! selection (annotated and imaged in every camera), the 17 joints in world coordinates, the
//! subject split, test-frame subsampling and errors for an annotation without `pose/3d`.
#![cfg(feature = "h36m")]

mod common;

use common::synth;
use data::{Dataset, Layout, OpenOptions};
use geometry::nalgebra::{Point3, Vector3};
use geometry::Rig;
use std::path::{Path, PathBuf};

const IDS: [&str; 3] = ["54138969", "55011271", "58860488"];
const FRAMES: usize = 12;

/// Joint `j` of frame number `f` in world coordinates.
fn joint(j: usize, f: i64) -> Point3<f64> {
    Point3::new(10.0 * f as f64 + j as f64, 2.0 * j as f64, 100.0 + f as f64)
}

/// Writes `annot.h5`: every camera annotates frames 1..=12 except camera 3 frame 4.
fn write_annot(path: &Path, rig: &Rig, with_pose: bool) {
    let (mut poses, mut frames, mut cameras) = (Vec::new(), Vec::new(), Vec::new());
    for (c, camera) in rig.cameras().iter().enumerate() {
        for f in 1..=FRAMES as i64 {
            if (c, f) == (2, 4) {
                continue;
            }
            for j in 0..32 {
                let p = camera.r * joint(j, f).coords + camera.t;
                poses.extend([p.x, p.y, p.z]);
            }
            frames.push(f);
            cameras.push(IDS[c].parse::<i64>().unwrap());
        }
    }
    let file = hdf5::File::create(path).unwrap();
    if with_pose {
        let pose = file.new_dataset::<f64>().shape([frames.len(), 32, 3]);
        pose.create("pose/3d").unwrap().write_raw(&poses).unwrap();
    }
    let n = frames.len();
    file.new_dataset::<i64>()
        .shape([n])
        .create("frame")
        .unwrap()
        .write_raw(&frames)
        .unwrap();
    file.new_dataset::<i64>()
        .shape([n])
        .create("camera")
        .unwrap()
        .write_raw(&cameras)
        .unwrap();
}

/// `S1/Directions-1` and `S9/Walking-1`; camera 2 has no image of frame 9.
fn h36m(dir: &Path) -> (PathBuf, Rig) {
    let source = dir.join("synth");
    synth(&source, FRAMES, true, false);
    let synth_rig =
        geometry::calib::anipose::read(&source.join("calibration/calibration.toml")).unwrap();
    let cameras = synth_rig.cameras().iter().zip(IDS).map(|(c, id)| {
        let mut c = c.clone();
        c.name = id.to_string();
        c
    });
    let rig = Rig::new(cameras.collect()).unwrap();
    let root = dir.join("processed");
    for (subject, action, session) in [
        ("S1", "Directions-1", "s01-d1"),
        ("S9", "Walking-1", "s02-d1"),
    ] {
        let subject_dir = root.join(subject);
        std::fs::create_dir_all(subject_dir.join(action)).unwrap();
        geometry::calib::anipose::write(&rig, &subject_dir.join("calibration.toml")).unwrap();
        write_annot(&subject_dir.join(action).join("annot.h5"), &rig, true);
        for (c, id) in IDS.iter().enumerate() {
            let images = subject_dir.join(action).join("imageSequence").join(id);
            std::fs::create_dir_all(&images).unwrap();
            for f in 1..=FRAMES {
                if (c, f) == (1, 9) {
                    continue;
                }
                let png = source.join(format!("frames/{session}/cam_{}/{:06}.png", c + 1, f - 1));
                let image = image::open(png).unwrap().into_rgb8();
                image.save(images.join(format!("img_{f:06}.jpg"))).unwrap();
            }
        }
    }
    let rig = geometry::calib::anipose::read(&root.join("S1/calibration.toml")).unwrap();
    (root, rig)
}

#[test]
fn sessions_keep_frames_seen_by_every_camera_with_world_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (root, rig) = h36m(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    assert_eq!(dataset.layout, Layout::H36m);
    let names: Vec<&str> = dataset.sessions.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["S1/Directions-1", "S9/Walking-1"]);
    let split = dataset.split.clone().unwrap();
    assert_eq!(
        (split.train, split.test),
        (vec![names[0].to_string()], vec![names[1].to_string()])
    );
    let kept: Vec<i64> = vec![1, 2, 3, 5, 6, 7, 8, 10, 11, 12];
    let session = &dataset.sessions[0];
    assert_eq!(session.rig.names(), IDS);
    assert_eq!(session.frame_count, kept.len());
    assert!(dataset
        .warnings
        .iter()
        .any(|w| w.contains("2 annotated frames left out")));
    let image = root.join("S1/Directions-1/imageSequence/55011271/img_000005.jpg");
    assert!(session.load_frame(1, 3).unwrap() == image::open(image).unwrap().into_rgb8());
    let truth = session.ground_truth().unwrap().unwrap();
    assert_eq!(truth.joint_names.len(), 17);
    assert_eq!(
        (
            truth.joint_names[4].as_str(),
            truth.joint_names[16].as_str()
        ),
        ("LHip", "RWrist")
    );
    for (t, &f) in kept.iter().enumerate() {
        for (k, j) in [(0, 0), (4, 6), (16, 27)] {
            let got = Vector3::from(truth.positions[t * 17 + k]);
            assert!(
                (got - joint(j, f).coords).norm() < 1e-9,
                "frame {f} joint {j}"
            );
        }
    }
    assert_eq!(session.rig.cameras()[0].k, rig.cameras()[0].k);

    let sparse = Dataset::open_with(
        &root,
        &OpenOptions {
            h36m_test_frame_step: 3,
            ..OpenOptions::default()
        },
    )
    .unwrap();
    assert_eq!(
        sparse.sessions[0].frame_count,
        kept.len(),
        "train sessions keep every frame"
    );
    assert_eq!(sparse.sessions[1].frame_count, 4);
}

#[test]
fn an_annotation_without_poses_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let (root, rig) = h36m(dir.path());
    let annot = root.join("S9/Walking-1/annot.h5");
    write_annot(&annot, &rig, false);
    let error = Dataset::open(&root).unwrap_err().to_string();
    assert!(
        error.contains("S9/Walking-1/annot.h5") && error.contains("pose/3d"),
        "{error}"
    );
    std::fs::write(&annot, b"not hdf5").unwrap();
    let error = Dataset::open(&root).unwrap_err().to_string();
    assert!(
        error.contains("annot.h5") && error.contains("HDF5"),
        "{error}"
    );
}

#[test]
fn a_pairs_second_frame_is_any_image_of_the_clock_annotated_or_not() {
    let dir = tempfile::tempdir().unwrap();
    let (root, _) = h36m(dir.path());
    let image = |session: &str, camera: &str, f: usize| {
        let path = root.join(format!("{session}/imageSequence/{camera}/img_{f:06}.jpg"));
        image::open(path).unwrap().into_rgb8()
    };
    let dataset = Dataset::open(&root).unwrap();
    let train = &dataset.sessions[0];
    // Session frame 2 is image 3; image 4 (one frame later) is not annotated by every camera,
    // yet it is recorded in every camera, so a pair may end there.
    assert!(train.has_frame_after(2, 1));
    for (view, camera) in IDS.iter().enumerate() {
        assert!(train.load_frame_after(view, 2, 1).unwrap() == image("S1/Directions-1", camera, 4));
    }
    // Image 9 is missing in camera 2: no pair from image 8 with a gap of 1.
    assert!(!train.has_frame_after(6, 1));
    // Subsampled test frames (every third: images 1, 5, 8, 12) keep the full clock.
    let sparse = Dataset::open_with(
        &root,
        &OpenOptions {
            h36m_test_frame_step: 3,
            ..OpenOptions::default()
        },
    )
    .unwrap();
    let test = &sparse.sessions[1];
    assert!(test.load_frame_after(0, 1, 2).unwrap() == image("S9/Walking-1", IDS[0], 7));
    assert!(!test.has_frame_after(3, 1), "nothing after the last image");
}
