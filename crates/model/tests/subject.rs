//! Subject-centred volumes on a synthetic recording: the label-free localiser's track places
//! a cube whose windows hold the subject in every view (checked with the ground truth the
//! test knows), a run trains and predicts in that mode, and keypoints come out in world
//! coordinates near the subject.

mod common;

use common::train_and_predict_subject;
use data::locate::{locate_session, track_path, LocateOptions};
use data::Dataset;
use model::subject::SubjectVolumes;

use std::path::{Path, PathBuf};

/// A synthetic rodent recording long enough for the localiser's background (2 sessions of
/// 120 frames, 3 cameras, 64 px), with its tracks written where datasets look for them.
fn located_dataset(dir: &Path) -> PathBuf {
    let root = dir.join("data");
    let config = data::SynthConfig {
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(120),
        cameras: 3,
        size: [64, 64],
        seed: 5,
        ..data::SynthConfig::default()
    };
    data::generate(&config, &root, false, &|_, _| {}).unwrap();
    let dataset = Dataset::open(&root).unwrap();
    let tracks = root.join(data::project::TRACKS);
    std::fs::create_dir_all(&tracks).unwrap();
    for session in &dataset.sessions {
        let track = locate_session(session, &LocateOptions::default(), &mut |_, _| {}).unwrap();
        track
            .write_csv(&track_path(&tracks, &session.name))
            .unwrap();
    }
    root
}

#[test]
fn the_subject_cube_holds_the_subject_in_every_view_and_a_run_trains_and_predicts_in_it() {
    let dir = tempfile::tempdir().unwrap();
    let root = located_dataset(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    let side = dataset
        .scene
        .subject_side
        .expect("the tracks suggest a side");
    assert!(side > 100.0 && side < 1000.0, "suggested side {side}");
    let sessions: Vec<usize> = (0..dataset.sessions.len()).collect();
    let volumes = SubjectVolumes::new(&dataset, &sessions, &dataset.scene).unwrap();
    for (i, session) in dataset.sessions.iter().enumerate() {
        let truth = session.ground_truth.as_ref().unwrap();
        let (mut inside, mut all) = (0, 0);
        for t in (0..session.frame_count).step_by(7) {
            let cube = volumes.cube(i, t).unwrap();
            for camera in cube.rig.cameras() {
                for joint in truth.pose(truth.row_of_frame(t).unwrap()) {
                    let p = camera
                        .project(&geometry::nalgebra::Point3::from(*joint))
                        .unwrap();
                    all += 1;
                    inside += usize::from(geometry::pixel::inside_image(p.x, p.y, camera.size));
                }
            }
        }
        let share = inside as f64 / all as f64;
        assert!(
            share > 0.99,
            "session {i}: {:.1} % of joints in the windows",
            100.0 * share
        );
    }

    let predicted = train_and_predict_subject(&root, &dir.path().join("run"), 4, 2);
    // World keypoints lie in their frame's cube: within half a side of the track's centre.
    for (session, prediction) in dataset.sessions.iter().zip(&predicted.sessions) {
        let track = session.track.as_ref().unwrap();
        for (t, pose) in prediction
            .poses
            .positions
            .chunks(prediction.poses.num_joints())
            .enumerate()
        {
            let centre = track.centre_at(t).unwrap();
            for p in pose {
                for k in 0..3 {
                    assert!(
                        (p[k] - centre[k]).abs() <= side / 2.0 + 1e-6,
                        "frame {t}: {p:?} vs {centre:?}"
                    );
                }
            }
        }
    }
}
