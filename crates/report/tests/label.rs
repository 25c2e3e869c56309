//! Labelled videos with known answers: a tiny synthetic recording (mp4 videos, as a real
//! one), keypoints written by hand at known 3D points (the true joints of a few frames), the
//! videos decoded back: the keypoint's colour at the pixel its camera projects it to, faded
//! where its confidence is low, the frame untouched where it is missing; the 3D video; and
//! each bad input refused with an error naming it, before anything is written; two shards
//! labelling the sessions between them side by side.

use data::video::{decode_range, probe};
use data::Dataset;
use draw::mix;
use geometry::nalgebra::Point3;
use geometry::pixel::rescale_pixel;
use image::RgbImage;
use pose::{KeypointArchive, PoseSequence};
use report::label::marks::keypoint_colour;
use report::label::turn::BACKGROUND;
use report::label::{
    disk_need, write_labelled_videos, LabelError, LabelOptions, LabelStyle, LabelledVideo,
};
use std::path::{Path, PathBuf};
use synth::SynthConfig;

/// Joints of the synthetic rodent used as keypoints (far apart in every view).
const JOINTS: [usize; 3] = [0, 4, 9];
/// Frames of each session.
const FRAMES: usize = 8;
/// Frame with keypoint 1 at low confidence and keypoint 2 missing.
const FADED: usize = 3;

struct Fixture {
    _dir: tempfile::TempDir,
    dataset: Dataset,
    predictions: PathBuf,
    out: PathBuf,
}

/// A two-session, two-camera synthetic recording in mp4 videos (96x64 px), and by-hand
/// predictions for its first session.
fn fixture() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("data");
    let config = SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(FRAMES),
        cameras: 2,
        size: [96, 64],
        png: false,
        video: true,
        arena: Some(500.0),
        ..SynthConfig::default()
    };
    synth::generate(&config, &root, false, &|_, _| {}).unwrap();
    let dataset = Dataset::open(&root).unwrap();
    assert!(dataset.sessions[0].is_video(), "frames decoded from mp4");
    let predictions = dir.path().join("predictions");
    std::fs::create_dir_all(&predictions).unwrap();
    let (archive, confidence) = by_hand(&dataset, 0, 0);
    pose::npz::write_scored_keypoint_archive(
        &predictions.join(format!("{}.npz", dataset.sessions[0].name)),
        &archive,
        &confidence,
    )
    .unwrap();
    Fixture {
        out: dir.path().join("labelled"),
        predictions,
        dataset,
        _dir: dir,
    }
}

/// Keypoints at the true joints [`JOINTS`] of session `index`, frames `0..FRAMES + extra`
/// (the truth of the last frame repeated past the end); keypoint 0 always confident,
/// keypoint 1 at a tenth of its usual confidence in frame [`FADED`], keypoint 2 missing there.
fn by_hand(dataset: &Dataset, index: usize, extra: usize) -> (KeypointArchive, Vec<f64>) {
    let truth = dataset.sessions[index].ground_truth().unwrap().unwrap();
    let mut positions = Vec::new();
    let mut confidence = Vec::new();
    for t in 0..FRAMES + extra {
        let row = truth.row_of_frame(t.min(FRAMES - 1)).unwrap();
        for (k, &joint) in JOINTS.iter().enumerate() {
            let missing = k == 2 && t == FADED;
            positions.push(if missing {
                [f64::NAN; 3]
            } else {
                truth.pose(row)[joint]
            });
            confidence.push(match (k, t == FADED) {
                (1, true) => 0.05,
                (2, true) => f64::NAN,
                _ => 0.5,
            });
        }
    }
    let archive = KeypointArchive {
        keypoints: PoseSequence::new(
            PoseSequence::keypoint_names(JOINTS.len()),
            (0..FRAMES + extra).collect(),
            positions,
        )
        .unwrap(),
        edges: vec![[0, 1]],
        edge_weights: vec![1.5],
        cameras: dataset.rig.cameras().to_vec(),
    };
    (archive, confidence)
}

fn options(fixture: &Fixture) -> LabelOptions {
    LabelOptions {
        predictions: fixture.predictions.clone(),
        out: fixture.out.clone(),
        sessions: Some(vec![fixture.dataset.sessions[0].name.clone()]),
        cameras: None,
        skeleton_3d: true,
        style: LabelStyle::default(),
        shard: None,
    }
}

fn decode(path: &Path) -> Vec<RgbImage> {
    let info = probe(path).unwrap();
    decode_range(&info, 0, info.frame_count(), None).unwrap()
}

/// Largest per-channel difference.
fn distance(a: [u8; 3], b: [u8; 3]) -> u8 {
    (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap()
}

fn mp4s(folder: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    if let Ok(entries) = std::fs::read_dir(folder) {
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                found.extend(mp4s(&path));
            } else if path.extension().is_some_and(|e| e == "mp4") {
                found.push(path);
            }
        }
    }
    found
}

#[test]
fn keypoints_are_drawn_at_their_projected_pixels_in_their_colours() {
    if !data::video::ffmpeg_available() {
        eprintln!("skipped: ffmpeg is not installed");
        return;
    }
    let fixture = fixture();
    let mut calls = Vec::new();
    let videos = write_labelled_videos(
        &fixture.dataset,
        &options(&fixture),
        None,
        &mut |done, total| calls.push((done, total)),
    )
    .unwrap();
    let session = &fixture.dataset.sessions[0];
    assert_eq!(videos.len(), 3, "two cameras and the 3D view");
    assert_eq!(
        calls.last(),
        Some(&(3 * FRAMES, 3 * FRAMES)),
        "progress in frames"
    );
    let (archive, _) = by_hand(&fixture.dataset, 0, 0);
    // (opaque, faded, missing) pixels checked, and the largest colour error seen.
    let mut checked = [0usize; 3];
    let mut worst = 0;
    for (view, camera) in session.rig.cameras().iter().enumerate() {
        let path = fixture
            .out
            .join(&session.name)
            .join(format!("{}.mp4", camera.name));
        let frames = decode(&path);
        assert_eq!(frames.len(), FRAMES, "{path:?}: every frame");
        // 96 px frames are enlarged 3x to reach 256 px.
        assert_eq!([frames[0].width(), frames[0].height()], [288, 192]);
        for t in [0, FADED, FRAMES - 1] {
            let original = draw::enlarge(&session.load_frame(view, t).unwrap(), 3);
            for (k, p) in archive.keypoints.pose(t).iter().enumerate() {
                let truth = session.ground_truth().unwrap().unwrap();
                let joint = truth.pose(truth.row_of_frame(t).unwrap())[JOINTS[k]];
                let Some(px) = camera.project(&Point3::from(joint)) else {
                    continue;
                };
                let (u, v) = (
                    rescale_pixel(px.x, 96, 288).round(),
                    rescale_pixel(px.y, 64, 192).round(),
                );
                if u < 0.0 || v < 0.0 || u >= 288.0 || v >= 192.0 {
                    continue;
                }
                let got = frames[t].get_pixel(u as u32, v as u32).0;
                let under = original.get_pixel(u as u32, v as u32).0;
                let (case, expected) = match (k, t == FADED) {
                    (2, true) => {
                        assert!(p[0].is_nan());
                        (2, under)
                    }
                    (1, true) => (1, mix(under, keypoint_colour(1), 0.25)),
                    _ => (0, keypoint_colour(k)),
                };
                checked[case] += 1;
                worst = worst.max(distance(got, expected));
                assert!(
                    distance(got, expected) <= 32,
                    "{} frame {t} keypoint {k} at ({u}, {v}): {got:?}, expected {expected:?} \
                     (frame {under:?})",
                    camera.name
                );
            }
        }
    }
    eprintln!("pixels checked (opaque, faded, missing): {checked:?}, largest error {worst}");
    assert!(
        checked[0] >= 10 && checked[1] >= 1 && checked[2] >= 1,
        "{checked:?}"
    );
    let turning = decode(&fixture.out.join(&session.name).join("skeleton-3d.mp4"));
    assert_eq!(turning.len(), FRAMES);
    let first = &turning[0];
    assert_eq!([first.width(), first.height()], [512, 512]);
    assert!(distance(first.get_pixel(2, 2).0, BACKGROUND) <= 8);
    for k in 0..JOINTS.len() {
        let near = first
            .pixels()
            .filter(|p| distance(p.0, keypoint_colour(k)) <= 40)
            .count();
        assert!(
            near >= 20,
            "keypoint {k} shows in the 3D view ({near} pixels)"
        );
    }
    assert_ne!(turning[0], turning[FRAMES - 1], "the view turns");
}

#[test]
fn the_videos_are_estimated_before_the_first_frame_and_take_no_more() {
    if !data::video::ffmpeg_available() {
        eprintln!("skipped: ffmpeg is not installed");
        return;
    }
    let fixture = fixture();
    let options = options(&fixture);
    let need = disk_need(&fixture.dataset, &options).unwrap();
    // Two cameras of 96x64 enlarged 3x to 288x192, and the 512x512 3D view, 8 frames each.
    let encoded = data::video::encoded_bytes;
    assert_eq!(
        need.bytes,
        2 * encoded([288, 192], FRAMES) + encoded([512, 512], FRAMES)
    );
    assert_eq!(need.path, fixture.out);
    assert!(
        need.what.starts_with("3 labelled video(s)"),
        "{}",
        need.what
    );
    let videos = write_labelled_videos(&fixture.dataset, &options, None, &mut |_, _| {}).unwrap();
    let written: u128 = videos
        .iter()
        .map(|v| u128::from(std::fs::metadata(&v.path).unwrap().len()))
        .sum();
    assert!(
        written <= need.bytes,
        "{written} bytes written, {} estimated",
        need.bytes
    );
}

#[test]
fn bad_input_is_refused_naming_it_before_anything_is_written() {
    if !data::video::ffmpeg_available() {
        eprintln!("skipped: ffmpeg is not installed");
        return;
    }
    let fixture = fixture();
    let second = fixture.dataset.sessions[1].name.clone();
    let first = fixture.dataset.sessions[0].name.clone();
    let fail = |options: &LabelOptions| {
        let error =
            write_labelled_videos(&fixture.dataset, options, None, &mut |_, _| {}).unwrap_err();
        assert!(mp4s(&fixture.out).is_empty(), "nothing written for {error}");
        (error.to_string(), error)
    };

    let mut without = options(&fixture);
    without.sessions = Some(vec![first.clone(), second.clone()]);
    let (message, error) = fail(&without);
    assert!(
        matches!(error, LabelError::NoPredictions { .. }),
        "{message}"
    );
    assert!(
        message.contains(&second) && message.contains("predict"),
        "{message}"
    );

    let mut all = options(&fixture);
    all.sessions = None;
    let (message, _) = fail(&all);
    assert!(
        message.contains(&second),
        "every session by default: {message}"
    );

    let mut unknown = options(&fixture);
    unknown.sessions = Some(vec!["s99-d1".into()]);
    let (message, _) = fail(&unknown);
    assert!(
        message.contains("s99-d1") && message.contains(&first),
        "{message}"
    );

    let mut camera = options(&fixture);
    camera.cameras = Some(vec!["cam_1".into(), "cam_9".into()]);
    let (message, error) = fail(&camera);
    assert!(
        matches!(error, LabelError::UnknownCamera { .. }),
        "{message}"
    );
    assert!(
        message.contains("cam_9") && message.contains("cam_2"),
        "{message}"
    );

    // Stopped (Ctrl-C) before the end: no partial video is left.
    let stop = std::sync::atomic::AtomicBool::new(true);
    let error = write_labelled_videos(
        &fixture.dataset,
        &options(&fixture),
        Some(&stop),
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(matches!(error, LabelError::Interrupted), "{error}");
    assert!(mp4s(&fixture.out).is_empty(), "unfinished videos removed");
    let leftovers: Vec<_> = std::fs::read_dir(fixture.out.join(&first))
        .unwrap()
        .collect();
    assert!(leftovers.is_empty(), "no temporaries: {leftovers:?}");

    // Predictions five frames longer than the videos.
    let (archive, confidence) = by_hand(&fixture.dataset, 0, 5);
    pose::npz::write_scored_keypoint_archive(
        &fixture.predictions.join(format!("{first}.npz")),
        &archive,
        &confidence,
    )
    .unwrap();
    let (message, error) = fail(&options(&fixture));
    assert!(
        matches!(error, LabelError::VideoTooShort { .. }),
        "{message}"
    );
    assert!(
        message.contains(&first)
            && message.contains(&format!("frame {}", FRAMES + 4))
            && message.contains(&format!("{FRAMES} frames"))
            && message.contains("cam_"),
        "{message}"
    );
}

#[test]
fn predictions_from_the_pose_csv_and_skeleton_label_too() {
    if !data::video::ffmpeg_available() {
        eprintln!("skipped: ffmpeg is not installed");
        return;
    }
    let fixture = fixture();
    let session = &fixture.dataset.sessions[0];
    let (archive, confidence) = by_hand(&fixture.dataset, 0, 0);
    std::fs::remove_file(fixture.predictions.join(format!("{}.npz", session.name))).unwrap();
    let cells = archive.keypoints.positions.len();
    pose::write_pose3d_csv(
        &fixture.predictions.join(format!("{}.csv", session.name)),
        &pose::Pose3d {
            poses: archive.keypoints.clone(),
            error: vec![f64::NAN; cells],
            ncams: vec![2; cells],
            score: confidence,
        },
    )
    .unwrap();
    let mut options = options(&fixture);
    options.cameras = Some(vec!["cam_2".into()]);
    options.skeleton_3d = false;
    let videos = write_labelled_videos(&fixture.dataset, &options, None, &mut |_, _| {}).unwrap();
    assert_eq!(videos.len(), 1);
    assert_eq!(videos[0].camera.as_deref(), Some("cam_2"));
    assert_eq!(decode(&videos[0].path).len(), FRAMES);
}

#[test]
fn shards_label_the_sessions_between_them_side_by_side() {
    let fixture = fixture();
    let (archive, confidence) = by_hand(&fixture.dataset, 1, 0);
    let second = &fixture.dataset.sessions[1].name;
    pose::npz::write_scored_keypoint_archive(
        &fixture.predictions.join(format!("{second}.npz")),
        &archive,
        &confidence,
    )
    .unwrap();
    let shard = |index| LabelOptions {
        sessions: None,
        skeleton_3d: false,
        shard: Some(run::Shard { index, count: 2 }),
        ..options(&fixture)
    };
    let (first, other) = std::thread::scope(|scope| {
        let label = |index| {
            let options = shard(index);
            let dataset = &fixture.dataset;
            scope.spawn(move || write_labelled_videos(dataset, &options, None, &mut |_, _| {}))
        };
        let (a, b) = (label(0), label(1));
        (a.join().unwrap().unwrap(), b.join().unwrap().unwrap())
    });
    let sessions = |videos: &[LabelledVideo]| {
        let mut names: Vec<String> = videos.iter().map(|v| v.session.clone()).collect();
        names.dedup();
        names
    };
    assert_eq!(
        sessions(&first),
        vec![fixture.dataset.sessions[0].name.clone()]
    );
    assert_eq!(sessions(&other), vec![second.clone()]);
    assert_eq!(first.len() + other.len(), 4, "two cameras of two sessions");
    assert_eq!(mp4s(&fixture.out).len(), 4);
}
