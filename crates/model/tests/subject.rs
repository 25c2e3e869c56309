//! Subject-centred volumes on a synthetic recording: the label-free localiser's track places
//! a cube whose windows hold the subject in every view (checked with the ground truth the
//! test knows), a run trains and predicts in that mode, and keypoints come out in world
//! coordinates near the subject. The silhouettes of the subject-centred crops hold the
//! subject's joints, and the silhouette loss trains in that mode.

mod common;

use common::train_and_predict_subject;
use data::track::track_path;
use data::Dataset;
use locate::{locate_session, LocateOptions};
use model::frames::frame_set_tensor;
use model::silhouette::{FrameOrigin, Silhouettes};
use model::subject::SubjectVolumes;
use std::sync::atomic::AtomicBool;

use std::path::{Path, PathBuf};

/// A synthetic rodent recording long enough for the localiser's background (2 sessions of
/// 120 frames, 3 cameras, 64 px), with its tracks written where datasets look for them.
fn located_dataset(dir: &Path) -> PathBuf {
    let root = dir.join("data");
    let config = synth::SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(120),
        cameras: 3,
        size: [64, 64],
        seed: 5,
        ..synth::SynthConfig::default()
    };
    synth::generate(&config, &root, false, &|_, _| {}).unwrap();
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
        let truth = session.ground_truth().unwrap().unwrap();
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

/// Input side of the silhouette tests.
const SIZE: u32 = 64;

/// Every 11th frame of every session of `dataset` seen through its subject cube shrunk by
/// `zoom` (1: the cube itself) at [`SIZE`] px, the frames made as training makes them (cut
/// to the cube's windows; when zoomed, cut to the unshrunk cube's windows at the stored size
/// and resampled): in how many views a silhouette was found, of how many, and how far (pixels)
/// each true joint, projected by the cube's cameras, lies from it.
fn silhouette_fit(dataset: &Dataset, zoom: f64) -> (usize, usize, Vec<f32>) {
    let sessions: Vec<usize> = (0..dataset.sessions.len()).collect();
    let volumes = SubjectVolumes::new(dataset, &sessions, &dataset.scene).unwrap();
    let silhouettes = Silhouettes::from_videos(dataset, &sessions, SIZE).unwrap();
    let stored_size = model::train::zoom::stored_size(SIZE, zoom - 1.0);
    let (mut views_found, mut views_all) = (0, 0);
    let mut joint_distances = Vec::new();
    for (i, session) in dataset.sessions.iter().enumerate() {
        let truth = session.ground_truth().unwrap().unwrap();
        let views: Vec<usize> = (0..session.rig.len()).collect();
        for t in (0..session.frame_count).step_by(11) {
            let cube = volumes.shrunk_cube(i, t, zoom).unwrap();
            let pixels = if zoom == 1.0 {
                let set = frame_set_tensor(dataset, i, (t, 0), &views, Some(&cube.windows), SIZE);
                Vec::<u8>::try_from(set.unwrap().view([-1])).unwrap()
            } else {
                let stored = volumes.cube(i, t).unwrap().windows;
                let set = frame_set_tensor(dataset, i, (t, 0), &views, Some(&stored), stored_size);
                let set = Vec::<u8>::try_from(set.unwrap().view([-1])).unwrap();
                let sizes = (stored_size, SIZE);
                model::train::zoom::rewindow(
                    &set,
                    sizes,
                    &[stored],
                    std::slice::from_ref(&cube.windows),
                )
            };
            let origin = FrameOrigin {
                session: i,
                windows: Some(&cube.windows),
            };
            let maps = silhouettes.maps(&pixels, &[origin], tch::Device::Cpu);
            let found = Vec::<bool>::try_from(maps.found.view([-1])).unwrap();
            let distances = Vec::<f32>::try_from(maps.distances.view([-1])).unwrap();
            for (v, camera) in cube.rig.cameras().iter().enumerate() {
                views_all += 1;
                if !found[v] {
                    continue;
                }
                views_found += 1;
                let camera = camera.resized(SIZE, SIZE);
                let map = &distances[v * (SIZE * SIZE) as usize..][..(SIZE * SIZE) as usize];
                for joint in truth.pose(truth.row_of_frame(t).unwrap()) {
                    let p = camera
                        .project(&geometry::nalgebra::Point3::from(*joint))
                        .unwrap();
                    let (x, y) = (p.x.round() as i64, p.y.round() as i64);
                    if (0..SIZE as i64).contains(&x) && (0..SIZE as i64).contains(&y) {
                        let pixels_away = map[(y * SIZE as i64 + x) as usize] * SIZE as f32 / 2.0;
                        joint_distances.push(pixels_away);
                    }
                }
            }
        }
    }
    (views_found, views_all, joint_distances)
}

/// The fit of [`silhouette_fit`] holds: a silhouette in 90 % of the views, the joints on it
/// (median within half a pixel, 90 % within 2 pixels).
fn assert_joints_on_silhouettes(dataset: &Dataset, zoom: f64) {
    let (views_found, views_all, mut joint_distances) = silhouette_fit(dataset, zoom);
    assert!(
        views_found as f64 >= 0.9 * views_all as f64,
        "zoom {zoom}: a silhouette in {views_found} of {views_all} views"
    );
    joint_distances.sort_by(f32::total_cmp);
    let median = joint_distances[joint_distances.len() / 2];
    let p90 = joint_distances[joint_distances.len() * 9 / 10];
    assert!(
        median <= 0.5 && p90 <= 2.0,
        "zoom {zoom}: joints lie {median} (median) and {p90} (90th percentile) pixels from the \
         silhouette"
    );
}

#[test]
fn the_crops_silhouettes_hold_the_joints_and_the_silhouette_loss_trains_in_them() {
    let dir = tempfile::tempdir().unwrap();
    let root = located_dataset(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    assert_joints_on_silhouettes(&dataset, 1.0);

    let mut overrides = common::tiny_overrides(2, 2);
    overrides.push("model.cube=\"subject\"".into());
    overrides.push("loss.w_silhouette=10.0".into());
    let preset = preset::Preset::resolve("cpu-small", None, &overrides).unwrap();
    let mut trainer = common::start_run(&root, &dir.path().join("run"), preset);
    let mut seen = Vec::new();
    trainer
        .run(&AtomicBool::new(false), &mut |m| seen.push(m.clone()))
        .unwrap();
    assert_eq!(seen.len(), 2);
    common::assert_total_is_recon_plus_silhouette(&seen, 10.0);
    eprintln!(
        "silhouette terms: {:?}",
        seen.iter().map(|m| m.silhouette).collect::<Vec<_>>()
    );
}

#[test]
fn zoomed_frames_and_cameras_agree_and_a_zoomed_run_trains() {
    let dir = tempfile::tempdir().unwrap();
    let root = located_dataset(dir.path());
    let dataset = Dataset::open(&root).unwrap();
    // The resampled frames show the subject where the shrunk cube's cameras project it.
    assert_joints_on_silhouettes(&dataset, 1.25);
    // The shrunk cube's windows are smaller than the stored ones, which they lie in.
    let sessions: Vec<usize> = (0..dataset.sessions.len()).collect();
    let volumes = SubjectVolumes::new(&dataset, &sessions, &dataset.scene).unwrap();
    let (shrunk, whole) = (
        volumes.shrunk_cube(0, 30, 1.25).unwrap(),
        volumes.cube(0, 30).unwrap(),
    );
    for (small, large) in shrunk.windows.iter().zip(&whole.windows) {
        assert!(small.side < large.side, "{small:?} vs {large:?}");
        assert!(small.x0 >= large.x0 - 1 && small.y0 >= large.y0 - 1);
        let end = |w: &data::window::Window| (w.x0 + w.side as i64, w.y0 + w.side as i64);
        assert!(end(small).0 <= end(large).0 + 1 && end(small).1 <= end(large).1 + 1);
    }

    let first_loss = |name: &str, zoom: &str| {
        let mut overrides = common::tiny_overrides(1, 1);
        overrides.push("model.cube=\"subject\"".into());
        overrides.push("loss.w_silhouette=10.0".into());
        overrides.push(format!("train.zoom_in={zoom}"));
        let preset = preset::Preset::resolve("cpu-small", None, &overrides).unwrap();
        let mut trainer = common::start_run(&root, &dir.path().join(name), preset);
        let stored_side = trainer.frames().0.size();
        let terms = trainer.train_step().unwrap();
        assert!(terms.recon.is_finite() && terms.silhouette.is_finite());
        (stored_side, terms.recon)
    };
    let (plain_side, plain) = first_loss("plain", "0.0");
    let (zoomed_side, zoomed) = first_loss("zoomed", "0.25");
    assert_eq!((plain_side, zoomed_side), (32, 40));
    assert!(
        (plain - zoomed).abs() > 1e-6 * plain.abs(),
        "the same reconstruction loss with and without zoom: {plain}"
    );
}
