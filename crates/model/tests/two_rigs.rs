//! Training across calibrations: an anipose project whose two recording days have different
//! rigs (other camera poses and intrinsics, another image size) trains in one run with each
//! batch sample seen by its own session's cameras, and on each rig the subject-centred cube
//! follows the subject (the localiser's centre near the true centroid, every keypoint in its
//! frame's cube).

mod common;

use common::train_and_predict_subject;
use data::track::track_path;
use data::Dataset;
use locate::{locate_session, LocateOptions};

use std::path::Path;

/// One synthetic day: the first session of 120 frames of 3 cameras at `size` pixels, from `seed`
/// (the generator places the cameras differently per seed), as anipose lays it out under
/// `project/<day>`: `videos-raw/walk-cam_N.mp4`, `calibration/calibration.toml`, and its
/// ground truth at `project/ground-truth/<day>/walk.csv`.
fn add_day(scratch: &Path, project: &Path, day: &str, seed: u64, size: [u32; 2]) {
    let source = scratch.join(format!("synth-{day}"));
    let config = synth::SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(120),
        cameras: 3,
        size,
        seed,
        png: false,
        video: true,
        ..synth::SynthConfig::default()
    };
    synth::generate(&config, &source, false, &|_, _| {}).unwrap();
    let videos = project.join(day).join("videos-raw");
    let calibration = project.join(day).join("calibration");
    let truth = project.join("ground-truth").join(day);
    for dir in [&videos, &calibration, &truth] {
        std::fs::create_dir_all(dir).unwrap();
    }
    for cam in 1..=3 {
        std::fs::copy(
            source.join(format!("videos-raw/s01-d1/cam_{cam}.mp4")),
            videos.join(format!("walk-cam_{cam}.mp4")),
        )
        .unwrap();
    }
    std::fs::copy(
        source.join("calibration/calibration.toml"),
        calibration.join("calibration.toml"),
    )
    .unwrap();
    std::fs::copy(
        source.join("ground-truth/s01-d1.csv"),
        truth.join("walk.csv"),
    )
    .unwrap();
}

#[test]
fn two_rigs_train_together_and_the_cube_follows_the_subject_on_each() {
    let dir = tempfile::tempdir().unwrap();
    let project = dir.path().join("project");
    add_day(dir.path(), &project, "day1", 11, [64, 64]);
    add_day(dir.path(), &project, "day2", 12, [80, 80]);
    std::fs::write(
        project.join("config.toml"),
        "video_extension = 'mp4'\n\n[triangulation]\ncam_regex = '-(cam_[0-9]+)$'\n",
    )
    .unwrap();
    let dataset = Dataset::open(&project).unwrap();
    assert_eq!(dataset.sessions.len(), 2);
    let (a, b) = (&dataset.sessions[0].rig, &dataset.sessions[1].rig);
    assert_ne!(a.cameras()[0].k, b.cameras()[0].k, "other intrinsics");
    assert_ne!(a.cameras()[0].t, b.cameras()[0].t, "other poses");
    let tracks = project.join(data::project::TRACKS);
    std::fs::create_dir_all(&tracks).unwrap();
    for session in &dataset.sessions {
        let track = locate_session(session, &LocateOptions::default(), &mut |_, _| {}).unwrap();
        track
            .write_csv(&track_path(&tracks, &session.name))
            .unwrap();
    }

    let predicted = train_and_predict_subject(&project, &dir.path().join("run"), 4, 4);
    let dataset = &predicted.dataset;
    let side = dataset.scene.subject_side.unwrap();
    for (session, prediction) in dataset.sessions.iter().zip(&predicted.sessions) {
        let track = session.track.as_ref().unwrap();
        let truth = session.ground_truth().unwrap().unwrap();
        let mut errors = Vec::new();
        for (t, pose) in prediction
            .poses
            .positions
            .chunks(prediction.poses.num_joints())
            .enumerate()
        {
            let centre = track.centre_at(t).unwrap();
            for p in pose {
                assert!((0..3).all(|k| (p[k] - centre[k]).abs() <= side / 2.0 + 1e-6));
            }
            let joints = truth.pose(truth.row_of_frame(t).unwrap());
            let true_centre: Vec<f64> = (0..3)
                .map(|k| joints.iter().map(|j| j[k]).sum::<f64>() / joints.len() as f64)
                .collect();
            errors.push(
                (0..3)
                    .map(|k| (centre[k] - true_centre[k]).powi(2))
                    .sum::<f64>()
                    .sqrt(),
            );
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        assert!(
            median < 0.1 * side,
            "{}: the cube's centre is {median:.1} from the subject (side {side:.0})",
            session.name
        );
    }
}
