//! Label-free subject localisation (`locate`) on synthetic benchmarks with exact
//! ground truth: the localised centre against the true centroid of the joints (read by the
//! tests only) in arenas of 500, 1000 and 2000 mm, a view without motion, a still session,
//! `frame_step`, video input, the suggested cube, the CSV file and the picture.

use data::track::SubjectTrack;
use data::{Dataset, Session};
use locate::{
    draw_track, estimate_backgrounds, locate_dataset, locate_session, measure_frame, LocateOptions,
};
use std::path::{Path, PathBuf};
use std::time::Instant;
use synth::SynthConfig;

/// A synthetic rodent dataset: 2 sessions of `frames` frames, 4 cameras.
fn synth(dir: &Path, arena: f64, frames: usize, size: [u32; 2], video: bool) -> Dataset {
    let out = dir.join(format!("arena{arena}"));
    let config = SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        frames: Some(frames),
        size,
        arena: Some(arena),
        png: !video,
        video,
        ..SynthConfig::default()
    };
    synth::generate(&config, &out, false, &|_, _| {}).expect("generate");
    Dataset::open(&out).expect("open")
}

/// A synthetic rodent of 2 sessions of `frames` PNG frames, 4 cameras at 128 px, in a
/// 1000 mm arena, under `imaging`'s light and sensor, every other effect off.
fn lit_rodent(imaging: synth::realism::Imaging, frames: usize) -> SynthConfig {
    SynthConfig {
        realism: synth::Realism {
            imaging,
            ..synth::Realism::clean()
        },
        sessions: 2,
        frames: Some(frames),
        size: [128, 128],
        arena: Some(1000.0),
        png: true,
        video: false,
        ..SynthConfig::default()
    }
}

/// The mean of the finite true joints of `frame` (tests only: the localiser never sees it).
fn true_centroid(session: &Session, frame: usize) -> Option<[f64; 3]> {
    let truth = session.ground_truth().ok()??;
    let row = truth.row_of_frame(frame)?;
    let finite: Vec<&[f64; 3]> = truth
        .pose(row)
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    if finite.is_empty() {
        return None;
    }
    let n = finite.len() as f64;
    Some([0, 1, 2].map(|a| finite.iter().map(|p| p[a]).sum::<f64>() / n))
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Per-frame distances between the track and the true centroid.
fn errors(session: &Session, track: &SubjectTrack) -> Vec<f64> {
    track
        .frames
        .iter()
        .zip(&track.centres)
        .filter_map(|(&t, &c)| Some(distance(c, true_centroid(session, t)?)))
        .collect()
}

fn percentile(values: &[f64], p: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    locate::size::percentile(&mut sorted, p).unwrap_or(f64::NAN)
}

/// Fraction of frames whose every true joint lies inside the cube of the suggested side
/// centred on the track.
fn cube_coverage(session: &Session, track: &SubjectTrack) -> f64 {
    let truth = session.ground_truth().unwrap().expect("truth");
    let half = track.suggested_side / 2.0;
    let mut inside = 0;
    for (&t, c) in track.frames.iter().zip(&track.centres) {
        let row = truth.row_of_frame(t).expect("row");
        inside += usize::from(
            truth
                .pose(row)
                .iter()
                .all(|p| (0..3).all(|a| !p[a].is_finite() || (p[a] - c[a]).abs() <= half)),
        );
    }
    inside as f64 / track.len() as f64
}

/// The largest distance between two true joints, median over frames (the body length).
fn body_length(session: &Session) -> f64 {
    let truth = session.ground_truth().unwrap().expect("truth");
    let lengths: Vec<f64> = (0..truth.num_frames())
        .map(|row| {
            let pose = truth.pose(row);
            pose.iter()
                .flat_map(|a| pose.iter().map(move |b| distance(*a, *b)))
                .fold(0.0, f64::max)
        })
        .collect();
    percentile(&lengths, 50.0)
}

/// Localises every session, prints the errors and returns (median, 90th percentile).
fn check_arena(arena: f64, options: &LocateOptions, label: &str) -> (f64, f64) {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), arena, 120, [128, 128], false);
    let start = Instant::now();
    let tracks = locate_dataset(&dataset, options, &mut |_, _, _| {}).expect("locate");
    let seconds = start.elapsed().as_secs_f64();
    let mut all = Vec::new();
    for (session, track) in dataset.sessions.iter().zip(&tracks) {
        assert_eq!(track.session, session.name);
        assert_eq!(track.len(), session.frame_count);
        let e = errors(session, track);
        let coverage = cube_coverage(session, track);
        eprintln!(
            "{label} arena {arena} mm, {}: median {:.1} mm, p90 {:.1} mm, max {:.1} mm; \
             measured {}/{} frames; size {:.0} mm (body length {:.0} mm), suggested side \
             {:.0} mm holds every joint in {:.1} % of frames",
            session.name,
            percentile(&e, 50.0),
            percentile(&e, 90.0),
            percentile(&e, 100.0),
            track.measured,
            track.processed,
            track.size,
            body_length(session),
            track.suggested_side,
            100.0 * coverage
        );
        assert!(
            coverage >= 0.99,
            "{}: the suggested cube holds the body in only {:.1} % of frames",
            session.name,
            100.0 * coverage
        );
        all.extend(e);
    }
    let frames: usize = tracks.iter().map(|t| t.processed).sum();
    let (median, p90) = (percentile(&all, 50.0), percentile(&all, 90.0));
    eprintln!(
        "{label} arena {arena} mm: median {median:.1} mm ({:.2} % of the arena), p90 {p90:.1} mm \
         ({:.2} %), {frames} frame sets in {seconds:.2} s = {:.0} frame sets/s (background \
         included)",
        100.0 * median / arena,
        100.0 * p90 / arena,
        frames as f64 / seconds
    );
    assert!(
        median < 0.02 * arena,
        "{label} arena {arena}: median error {median:.1} mm is not under 2 % of the arena"
    );
    (median, p90)
}

#[test]
fn centres_are_within_two_percent_of_a_500_mm_arena() {
    check_arena(500.0, &LocateOptions::default(), "default");
}

#[test]
fn centres_are_within_two_percent_of_a_1000_mm_arena() {
    check_arena(1000.0, &LocateOptions::default(), "default");
}

#[test]
fn centres_are_within_two_percent_of_a_2000_mm_arena() {
    check_arena(2000.0, &LocateOptions::default(), "default");
}

#[test]
fn every_fourth_frame_stays_within_tolerance() {
    let options = LocateOptions {
        frame_step: 4,
        ..LocateOptions::default()
    };
    check_arena(1000.0, &options, "frame_step 4");
}

/// The PNG files of view `camera` of `session` in frame order.
fn frame_files(root: &Path, session: &str, camera: &str) -> Vec<PathBuf> {
    let dir = root.join("frames").join(session).join(camera);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    files.sort();
    files
}

/// Makes every frame of view `camera` of `session` a copy of its first frame.
fn freeze_view(root: &Path, session: &str, camera: &str) {
    let files = frame_files(root, session, camera);
    assert!(files.len() > 2);
    for file in &files[1..] {
        std::fs::copy(&files[0], file).expect("copy");
    }
}

#[test]
fn a_view_without_motion_is_dropped_and_the_others_triangulate() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 120, [128, 128], false);
    let frozen = dataset.rig.cameras()[2].name.clone();
    let name = dataset.sessions[0].name.clone();
    freeze_view(&dataset.root, &name, &frozen);
    let dataset = Dataset::open(&dataset.root).expect("reopen");
    let session = &dataset.sessions[0];
    let options = LocateOptions::default();
    let backgrounds = estimate_backgrounds(session, &options).expect("backgrounds");
    for t in [10, 60, 110] {
        let (detections, triangulated) =
            measure_frame(session, &backgrounds, &options, t).expect("measure");
        assert!(
            detections[2].is_none(),
            "frame {t}: the still view shows no foreground"
        );
        let triangulated = triangulated.expect("three views triangulate");
        assert_eq!(triangulated.views, vec![0, 1, 3], "frame {t}");
        assert!(triangulated.confidence <= 0.75 + 1e-12);
    }
    let track = locate_session(session, &options, &mut |_, _| {}).expect("locate");
    let e = errors(session, &track);
    let (median, p90) = (percentile(&e, 50.0), percentile(&e, 90.0));
    eprintln!(
        "view {frozen} still, arena 1000 mm: median {median:.1} mm, p90 {p90:.1} mm, measured \
         {}/{} frames",
        track.measured, track.processed
    );
    assert_eq!(track.measured, track.processed);
    assert!(median < 20.0, "median {median:.1} mm");
}

#[test]
fn a_session_where_nothing_moves_is_an_error_naming_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 40, [128, 128], false);
    let name = dataset.sessions[0].name.clone();
    for camera in dataset.rig.cameras() {
        freeze_view(&dataset.root, &name, &camera.name);
    }
    let dataset = Dataset::open(&dataset.root).expect("reopen");
    let error = locate_session(
        &dataset.sessions[0],
        &LocateOptions::default(),
        &mut |_, _| {},
    )
    .expect_err("nothing moves");
    let message = error.to_string();
    eprintln!("still session: {message}");
    assert!(message.contains(&name), "{message}");
    assert!(message.contains("no moving subject"), "{message}");
    // The other session is unaffected, and locate_dataset stops at the still one.
    assert!(locate_session(
        &dataset.sessions[1],
        &LocateOptions::default(),
        &mut |_, _| {}
    )
    .is_ok());
    assert!(locate_dataset(&dataset, &LocateOptions::default(), &mut |_, _, _| {}).is_err());
}

#[test]
fn the_localiser_never_reads_ground_truth_and_reports_progress() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 500.0, 60, [128, 128], false);
    let session = &dataset.sessions[0];
    let mut calls = Vec::new();
    let with_truth = locate_session(session, &LocateOptions::default(), &mut |done, total| {
        calls.push((done, total))
    })
    .expect("locate");
    let mut blind = session.clone();
    blind.truth = data::truth::GroundTruth::Absent;
    let without =
        locate_session(&blind, &LocateOptions::default(), &mut |_, _| {}).expect("locate");
    assert_eq!(with_truth, without);
    let total = calls[0].1;
    assert_eq!(calls.last(), Some(&(total, total)));
    assert!(calls.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 == total));
    assert_eq!(total, 32 + 60);
}

#[test]
fn a_person_in_a_room_is_localised_too() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("human");
    let config = SynthConfig {
        realism: synth::Realism::clean(),
        skeleton: "human".into(),
        sessions: 2,
        frames: Some(100),
        ..SynthConfig::default()
    };
    synth::generate(&config, &out, false, &|_, _| {}).expect("generate");
    let dataset = Dataset::open(&out).expect("open");
    let side = dataset.scene.cube_side;
    let tracks =
        locate_dataset(&dataset, &LocateOptions::default(), &mut |_, _, _| {}).expect("locate");
    let mut all = Vec::new();
    for (session, track) in dataset.sessions.iter().zip(&tracks) {
        let coverage = cube_coverage(session, track);
        eprintln!(
            "human, room {side} mm, {}: size {:.0} mm (body {:.0} mm), suggested side {:.0} mm \
             holds every joint in {:.1} % of frames",
            session.name,
            track.size,
            body_length(session),
            track.suggested_side,
            100.0 * coverage
        );
        assert!(coverage >= 0.99, "{coverage}");
        all.extend(errors(session, track));
    }
    let (median, p90) = (percentile(&all, 50.0), percentile(&all, 90.0));
    eprintln!(
        "human, room {side} mm: median {median:.1} mm ({:.2} %), p90 {p90:.1} mm ({:.2} %)",
        100.0 * median / side,
        100.0 * p90 / side
    );
    assert!(median < 0.02 * side, "median {median:.1} mm");
}

#[test]
fn tracks_round_trip_through_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 40, [128, 128], false);
    let track = locate_session(
        &dataset.sessions[0],
        &LocateOptions::default(),
        &mut |_, _| {},
    )
    .expect("locate");
    let out = dir.path().join("tracks");
    std::fs::create_dir(&out).expect("mkdir");
    let path = out.join("s01-d1.csv");
    track.write_csv(&path).expect("write");
    assert_eq!(SubjectTrack::read_csv(&path).expect("read"), track);
    // Written atomically: nothing but the file is left in the folder.
    assert_eq!(std::fs::read_dir(&out).expect("list").count(), 1);
    let text = std::fs::read_to_string(&path).expect("text");
    assert!(
        text.starts_with("# bkind3d subject track\n# session = s01-d1\n"),
        "{text}"
    );
    assert!(text.contains("\nframe,x,y,z,confidence\n0,"), "{text}");
    // A tracks folder of an earlier version (no marker) is taken over as locate's when it
    // holds only tracks and their pictures, and left alone when it holds anything else.
    std::fs::write(out.join("s01-d1.png"), "a picture").expect("write");
    std::fs::write(out.join("notes.txt"), "the user's").expect("write");
    locate::adopt_unmarked(&out).expect("adopt");
    assert!(!out.join(files::output::MARKER).exists());
    std::fs::remove_file(out.join("notes.txt")).expect("remove");
    locate::adopt_unmarked(&out).expect("adopt");
    assert!(matches!(
        files::output::check_replaceable(&out, locate::LOCATE),
        Ok(files::output::Found::Own(_))
    ));
    std::fs::remove_file(out.join(files::output::MARKER)).expect("remove");
    std::fs::remove_file(out.join("s01-d1.png")).expect("remove");
    // A broken row is reported with its file and line.
    let broken = text.replacen("\n3,", "\n3,oops,", 1);
    std::fs::write(&path, broken).expect("write");
    let message = SubjectTrack::read_csv(&path)
        .expect_err("broken")
        .to_string();
    assert!(
        message.contains("s01-d1.csv") && message.contains("line 14"),
        "{message}"
    );
    std::fs::write(&path, "frame,x,y,z,confidence\n").expect("write");
    assert!(SubjectTrack::read_csv(&path).is_err());
}

#[test]
fn the_picture_shows_every_view_with_the_track() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 40, [128, 128], false);
    let session = &dataset.sessions[0];
    let track = locate_session(session, &LocateOptions::default(), &mut |_, _| {}).expect("locate");
    let path = dir.path().join("track.png");
    draw_track(session, &track, &path).expect("draw");
    // To look at it: BKIND3D_LOCATE_PICTURE=/tmp/track.png cargo test ... the_picture
    if let Some(copy) = std::env::var_os("BKIND3D_LOCATE_PICTURE") {
        std::fs::copy(&path, copy).expect("copy the picture");
    }
    let picture = image::open(&path).expect("png").into_rgb8();
    // Four views enlarged twice (256 px) with 4 px gaps.
    assert_eq!(picture.dimensions(), (4 * 260 + 4, 256 + 8));
    // Every panel shows the centre (red disc), the track (yellow) and the cube (blue).
    for panel in 0..4u32 {
        let x0 = 4 + panel * 260;
        let count = |colour: [u8; 3]| {
            (x0..x0 + 256)
                .flat_map(|x| (4..260).map(move |y| (x, y)))
                .filter(|&(x, y)| picture.get_pixel(x, y).0 == colour)
                .count()
        };
        let (red, yellow, blue) = (
            count([240, 40, 40]),
            count([255, 220, 40]),
            count([80, 200, 255]),
        );
        assert!(red >= 20, "panel {panel}: {red} centre pixels");
        assert!(yellow >= 10, "panel {panel}: {yellow} track pixels");
        assert!(blue >= 100, "panel {panel}: {blue} cube pixels");
    }
}

#[test]
fn video_recordings_are_localised_too() {
    if std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_err()
    {
        eprintln!("ffmpeg is not installed: video localisation not tested");
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 120, [128, 128], true);
    assert!(dataset.sessions[0].is_video());
    let options = LocateOptions::default();
    let start = Instant::now();
    let tracks = locate_dataset(&dataset, &options, &mut |_, _, _| {}).expect("locate");
    let seconds = start.elapsed().as_secs_f64();
    let mut all = Vec::new();
    for (session, track) in dataset.sessions.iter().zip(&tracks) {
        let backgrounds = estimate_backgrounds(session, &options).expect("backgrounds");
        eprintln!(
            "video {}: thresholds {:?}, noise median/MAD {:?}",
            session.name,
            backgrounds.iter().map(|b| b.threshold).collect::<Vec<_>>(),
            backgrounds
                .iter()
                .map(|b| (b.noise_median, b.noise_mad))
                .collect::<Vec<_>>()
        );
        all.extend(errors(session, track));
    }
    let (median, p90) = (percentile(&all, 50.0), percentile(&all, 90.0));
    eprintln!(
        "video (x264) arena 1000 mm: median {median:.1} mm, p90 {p90:.1} mm; {} frame sets in \
         {seconds:.2} s",
        tracks.iter().map(|t| t.processed).sum::<usize>()
    );
    assert!(median < 20.0, "median {median:.1} mm");
}

#[test]
fn sensor_noise_raises_the_threshold_and_the_subject_is_still_found() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 120, [128, 128], false);
    let name = dataset.sessions[0].name.clone();
    // Uniform noise in [-10, 10] (sigma 5.8 grey levels) on every channel of every frame.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for camera in dataset.rig.cameras() {
        for file in frame_files(&dataset.root, &name, &camera.name) {
            let mut frame = image::open(&file).expect("png").into_rgb8();
            for value in frame.iter_mut() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let noise = (state % 21) as i32 - 10;
                *value = (i32::from(*value) + noise).clamp(0, 255) as u8;
            }
            frame.save(&file).expect("save");
        }
    }
    let dataset = Dataset::open(&dataset.root).expect("reopen");
    let session = &dataset.sessions[0];
    let options = LocateOptions::default();
    let backgrounds = estimate_backgrounds(session, &options).expect("backgrounds");
    let track = locate_session(session, &options, &mut |_, _| {}).expect("locate");
    let e = errors(session, &track);
    let (median, p90) = (percentile(&e, 50.0), percentile(&e, 90.0));
    eprintln!(
        "noise sigma 5.8, arena 1000 mm: thresholds {:?}, noise median/MAD {:?}; median \
         {median:.1} mm, p90 {p90:.1} mm, measured {}/{}",
        backgrounds.iter().map(|b| b.threshold).collect::<Vec<_>>(),
        backgrounds
            .iter()
            .map(|b| (b.noise_median, b.noise_mad))
            .collect::<Vec<_>>(),
        track.measured,
        track.processed
    );
    assert!(backgrounds
        .iter()
        .all(|b| b.threshold > options.min_threshold));
    assert!(median < 20.0, "median {median:.1} mm");
}

/// Per-frame errors of the sessions of a 1000 mm arena with the benchmark's default light and
/// sensor (auto-exposure, white balance, drift, flicker, noise, tinted shadows; clean motion,
/// no distractors), localised with and without light correction.
/// Makes frames `from..` of every view of `session` copies of frame `from`: the subject
/// stops there and rests for the rest of the session. With `noise` > 0, each copy gets its
/// own sensor noise: every channel of every pixel moved by a triangular variate of that
/// standard deviation (grey levels), from a fixed-seed generator.
fn rest_from(root: &Path, session: &Session, from: usize, noise: f64) {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for camera in session.rig.cameras() {
        let files = frame_files(root, &session.name, &camera.name);
        let still = image::open(&files[from]).expect("frame").to_rgb8();
        for file in &files[from + 1..] {
            let mut copy = still.clone();
            if noise > 0.0 {
                let spread = noise * 6f64.sqrt();
                for value in copy.iter_mut() {
                    let step = spread * (uniform() - uniform());
                    *value = (f64::from(*value) + step).round().clamp(0.0, 255.0) as u8;
                }
            }
            copy.save(file).expect("save");
        }
    }
}

/// Localises a session of the synthetic rodent (1000 mm arena, 128 px) in which it walks
/// for 100 frames (from where it sat at the start to the far side of the arena, where it
/// rears) and rests still for the other 140 (58 % of the session), with and without the
/// subject-free background; returns per variant the median errors while it walks and while
/// it rests and the frames measured.
fn resting_session(
    imaging: synth::realism::Imaging,
    noise: f64,
    label: &str,
) -> [(f64, f64, usize); 2] {
    let dir = tempfile::tempdir().expect("tempdir");
    let root = dir.path().join("resting");
    let config = lit_rodent(imaging, 240);
    synth::generate(&config, &root, false, &|_, _| {}).expect("generate");
    let dataset = Dataset::open(&root).expect("open");
    let (frames, from) = (240, 100);
    rest_from(&root, &dataset.sessions[0], from, noise);
    let dataset = Dataset::open(&root).expect("reopen");
    let session = &dataset.sessions[0];
    let resting = true_centroid(session, from).expect("truth");
    let measure = |subject_free_background: bool| {
        let options = LocateOptions {
            subject_free_background,
            ..LocateOptions::default()
        };
        let track = locate_session(session, &options, &mut |_, _| {}).expect("locate");
        let e: Vec<f64> = (0..frames)
            .map(|t| {
                let truth = if t < from {
                    true_centroid(session, t).expect("truth")
                } else {
                    resting
                };
                distance(track.centres[t], truth)
            })
            .collect();
        (
            percentile(&e[..from], 50.0),
            percentile(&e[from..], 50.0),
            track.measured,
        )
    };
    let free = measure(true);
    let plain = measure(false);
    eprintln!(
        "{label}: resting for {} of {frames} frames, 1000 mm arena: subject-free background \
         median {:.1} mm walking, {:.1} mm resting, {} frames measured; plain median {:.1} mm \
         walking, {:.1} mm resting, {} measured",
        frames - from,
        free.0,
        free.1,
        free.2,
        plain.0,
        plain.1,
        plain.2
    );
    [free, plain]
}

/// A subject resting for most of the session: the plain median holds it, so it is lost
/// while it rests and its resting place is found as a ghost before; the subject-free
/// background finds it in every frame, within `tolerance` mm at the median while it walks
/// and while it rests.
fn check_resting(imaging: synth::realism::Imaging, noise: f64, tolerance: f64, label: &str) {
    let [(walking, resting, measured), (_, _, plain_measured)] =
        resting_session(imaging, noise, label);
    assert!(
        walking < tolerance && resting < tolerance,
        "{label}: medians {walking:.1} and {resting:.1} mm"
    );
    assert!(
        measured >= 240 * 95 / 100,
        "{label}: {measured}/240 measured"
    );
    assert!(
        plain_measured < 240 * 3 / 4,
        "{label}: the plain median should lose the resting subject: {plain_measured}/240"
    );
}

#[test]
fn a_subject_resting_for_most_of_the_session_is_found_while_it_rests() {
    check_resting(synth::Realism::clean().imaging, 0.0, 20.0, "clean");
}

/// The default benchmark's light and sensor (auto-exposure, drift, flicker, noise, tinted
/// shadows), with fresh noise in every resting frame. The rearing pose it rests in is found
/// 23-28 mm from the joints' mean in the frames before it stops, as it is while it rests.
#[test]
fn a_resting_subject_is_found_under_changing_light_and_sensor_noise() {
    let imaging = synth::Realism::default().imaging;
    let noise = imaging.noise;
    check_resting(imaging, noise, 40.0, "light and noise");
}

#[test]
fn changing_light_is_matched_before_the_background_is_subtracted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = lit_rodent(synth::Realism::default().imaging, 150);
    let root = dir.path().join("light");
    synth::generate(&config, &root, false, &|_, _| {}).expect("generate");
    let dataset = Dataset::open(&root).expect("open");
    let measure = |correct_light: bool| {
        let options = LocateOptions {
            correct_light,
            ..LocateOptions::default()
        };
        let tracks = locate_dataset(&dataset, &options, &mut |_, _, _| {}).expect("locate");
        let mut all = Vec::new();
        let mut measured = 0;
        for (session, track) in dataset.sessions.iter().zip(&tracks) {
            all.extend(errors(session, track));
            measured += track.measured;
        }
        let frames: usize = tracks.iter().map(|t| t.processed).sum();
        (
            percentile(&all, 50.0),
            percentile(&all, 90.0),
            measured,
            frames,
        )
    };
    let (median, p90, measured, frames) = measure(true);
    let (plain_median, plain_p90, plain_measured, _) = measure(false);
    eprintln!(
        "changing light, 1000 mm arena: corrected median {median:.1} mm, p90 {p90:.1} mm, \
         {measured}/{frames} frames measured; uncorrected median {plain_median:.1} mm, p90 \
         {plain_p90:.1} mm, {plain_measured}/{frames}"
    );
    assert!(median < 20.0, "median {median:.1} mm");
    assert!(
        measured * 100 >= frames * 95,
        "{measured}/{frames} frames measured"
    );
    assert!(
        p90 < 0.75 * plain_p90 || measured > plain_measured + frames / 20,
        "the correction should matter here: p90 {p90:.1} against {plain_p90:.1} mm, \
         {measured} against {plain_measured} frames"
    );
}

#[test]
fn bad_options_are_refused_with_their_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let dataset = synth(dir.path(), 1000.0, 10, [64, 64], false);
    for (options, name) in [
        (
            LocateOptions {
                frame_step: 0,
                ..LocateOptions::default()
            },
            "frame_step",
        ),
        (
            LocateOptions {
                median_window: 4,
                ..LocateOptions::default()
            },
            "median_window",
        ),
        (
            LocateOptions {
                background_frames: 1,
                ..LocateOptions::default()
            },
            "background_frames",
        ),
        (
            LocateOptions {
                side_factor: f64::NAN,
                ..LocateOptions::default()
            },
            "side_factor",
        ),
    ] {
        let message = locate_session(&dataset.sessions[0], &options, &mut |_, _| {})
            .expect_err(name)
            .to_string();
        assert!(message.contains(name), "{message}");
    }
}

/// Times the localiser on a fresh dataset of 2 sessions x `frames` frames of `size`.
fn speed(size: [u32; 2], frames: usize) {
    let dir = tempfile::tempdir().expect("tempdir");
    let start = Instant::now();
    let dataset = synth(dir.path(), 1000.0, frames, size, false);
    let label = format!("{}x{} x 4 views", size[0], size[1]);
    eprintln!(
        "{label}: generated 2 x {frames} frame sets in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let session = &dataset.sessions[0];
    let options = LocateOptions::default();
    let views: Vec<usize> = (0..session.view_count()).collect();
    let start = Instant::now();
    for t in 0..session.frame_count {
        session.load_views(&views, t).expect("decode");
    }
    let decode = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let backgrounds = estimate_backgrounds(session, &options).expect("backgrounds");
    let background = start.elapsed().as_secs_f64();
    // Detection alone, on frames decoded beforehand (16 frame sets).
    let decoded: Vec<Vec<image::RgbImage>> = (0..16)
        .map(|t| session.load_views(&views, t).expect("decode"))
        .collect();
    let start = Instant::now();
    for frame_set in &decoded {
        for (image, background) in frame_set.iter().zip(&backgrounds) {
            locate::detect(image, background, &options);
        }
    }
    let detect = start.elapsed().as_secs_f64() / decoded.len() as f64;
    drop(decoded);
    let start = Instant::now();
    let track = locate_session(session, &options, &mut |_, _| {}).expect("locate");
    let whole = start.elapsed().as_secs_f64();
    let n = session.frame_count as f64;
    let e = errors(session, &track);
    eprintln!(
        "{label}, {n} frames: PNG decoding alone {:.1} frame sets/s (2 threads); detection \
         alone {:.1} frame sets/s (1 thread); background ({} frames) {background:.2} s; \
         locate_session {whole:.2} s = {:.1} frame sets/s (background, decoding and \
         everything included); median error {:.1} mm",
        n / decode,
        1.0 / detect,
        session.frame_count.min(options.background_frames),
        n / whole,
        percentile(&e, 50.0)
    );
}

/// Frame sets per second at the benchmark's 128 px: run with
/// `cargo test -p bkind3d-locate --test locate -- --ignored speed_at --nocapture`.
#[test]
#[ignore]
fn speed_at_128_px() {
    speed([128, 128], 600);
}

/// Frame sets per second at Rat7M's resolution (1328 x 1048; 90 frames, so that the rat
/// moves enough for the median background).
#[test]
#[ignore]
fn speed_at_1328x1048() {
    speed([1328, 1048], 90);
}

/// The design choices measured against each other, per arena: median and 90th-percentile
/// errors of the track, how many views each frame was triangulated from, and the cube side
/// (in subject sizes) that would hold every joint. Run with
/// `cargo test -p bkind3d-locate --test locate -- --ignored compare_variants --nocapture`.
#[test]
#[ignore]
fn compare_variants() {
    use locate::{CentreMethod, ShadowModel, ThresholdMethod};
    let base = LocateOptions::default();
    let variants: Vec<(&str, LocateOptions)> = vec![
        ("default", base.clone()),
        (
            "no shadow suppression",
            LocateOptions {
                shadows: None,
                ..base.clone()
            },
        ),
        (
            "no reconstruction",
            LocateOptions {
                reconstruct: false,
                ..base.clone()
            },
        ),
        (
            "no opening",
            LocateOptions {
                opening_radius: 0,
                ..base.clone()
            },
        ),
        (
            "mask centroid",
            LocateOptions {
                centre: CentreMethod::MaskCentroid,
                ..base.clone()
            },
        ),
        (
            "Otsu threshold",
            LocateOptions {
                threshold: ThresholdMethod::Otsu,
                ..base.clone()
            },
        ),
        (
            "shadow darkest 0.6",
            LocateOptions {
                shadows: Some(ShadowModel {
                    darkest: 0.6,
                    chroma: 0.05,
                }),
                ..base.clone()
            },
        ),
        (
            "shadow chroma 0.1",
            LocateOptions {
                shadows: Some(ShadowModel {
                    darkest: 0.4,
                    chroma: 0.1,
                }),
                ..base.clone()
            },
        ),
        (
            "no smoothing",
            LocateOptions {
                median_window: 1,
                mean_window: 1,
                ..base.clone()
            },
        ),
    ];
    for arena in [500.0, 1000.0, 2000.0] {
        let dir = tempfile::tempdir().expect("tempdir");
        let dataset = synth(dir.path(), arena, 120, [128, 128], false);
        for (label, options) in &variants {
            let mut all = Vec::new();
            let mut views = [0usize; 5];
            let mut need = Vec::new();
            for session in &dataset.sessions {
                let truth = session.ground_truth().unwrap().expect("truth");
                let track = locate_session(session, options, &mut |_, _| {}).expect("locate");
                all.extend(errors(session, &track));
                let backgrounds = estimate_backgrounds(session, options).expect("backgrounds");
                for t in 0..session.frame_count {
                    let (_, m) = measure_frame(session, &backgrounds, options, t).expect("measure");
                    let Some(m) = m else {
                        views[0] += 1;
                        continue;
                    };
                    views[m.views.len()] += 1;
                    let pose = truth.pose(truth.row_of_frame(t).expect("row"));
                    let reach = pose
                        .iter()
                        .map(|q| {
                            (0..3)
                                .map(|a| (q[a] - m.point[a]).abs())
                                .fold(0.0, f64::max)
                        })
                        .fold(0.0, f64::max);
                    need.push(2.0 * reach / m.size);
                }
            }
            eprintln!(
                "arena {arena:>4} mm, {label:<22}: median {:>5.1} mm, p90 {:>5.1} mm; frames by \
                 views used (0-4) {views:?}; cube side / size needed p50 {:.2} p99 {:.2}",
                percentile(&all, 50.0),
                percentile(&all, 90.0),
                percentile(&need, 50.0),
                percentile(&need, 99.0)
            );
        }
    }
}
