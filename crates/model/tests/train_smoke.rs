//! Training end to end on a tiny synthetic dataset (run folder, log, checkpoints, prediction
//! from all cameras and from a subset), and bad input refused with a clear error before any
//! training step: fewer than 2 cameras, frames of different sizes across views, a cube no
//! camera sees, a NaN in a camera matrix. The floor under each keypoint's strongest edge. The
//! silhouette loss. The paper's baselines end to end.

mod common;

use common::{frames_dir, quiet, start_run, tiny_dataset, tiny_overrides, tiny_preset};
use data::OpenOptions;
use model::predict::Predictor;
use model::train::{RunEnd, Trainer};
use preset::Preset;
use run::{metrics, RunConfig};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use tch::Device;

/// Trainer::start's error on `data`, and a check that no run was begun.
fn start_error(data: &Path, run: &Path) -> String {
    let result = Trainer::start(
        data,
        &OpenOptions::default(),
        tiny_preset(2, 1),
        Device::Cpu,
        run,
        &frames_dir(run),
        &mut quiet,
    );
    let message = match result {
        Ok(_) => panic!("bad input was accepted"),
        Err(error) => error.to_string(),
    };
    assert!(
        !run.join("checkpoints").exists(),
        "training began despite: {message}"
    );
    message
}

fn edit(path: &Path, change: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    let changed = change(&text);
    assert_ne!(
        text,
        changed,
        "the edit of {} changed nothing",
        path.display()
    );
    std::fs::write(path, changed).unwrap();
}

#[test]
fn tiny_run_trains_checkpoints_and_predicts() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let run = dir.path().join("run");
    let mut trainer = start_run(&data, &run, tiny_preset(4, 2));
    assert!(trainer.frames().0.bytes() > 0);
    // One training session of 12 frames, gap 2 -> 10 pairs, batch 2 -> 5 steps per epoch.
    assert_eq!(trainer.pairs(), (10, 5));
    assert_eq!(
        trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap(),
        RunEnd::Finished
    );
    let log = metrics::read(&run.join("metrics.jsonl")).unwrap();
    assert_eq!(
        log.iter().map(|m| m.step).collect::<Vec<_>>(),
        vec![1, 2, 3, 4]
    );
    assert!(log.iter().all(|m| m.total.is_finite() && m.recon > 0.0));
    assert!(run.join("checkpoints/step-000002.json").exists());
    assert!(run.join("checkpoints/step-000004.safetensors").exists());
    assert!(run.join("final.json").exists());
    let config = RunConfig::read(&run).unwrap();
    assert_eq!(config.data, data);
    assert_eq!(config.preset.train.steps, 4);

    let earlier = Predictor::load(&run, Some(2), Device::Cpu).unwrap();
    assert_eq!(earlier.step, 2);
    assert!(earlier.weights.ends_with("checkpoints/step-000002.json"));
    let missing = Predictor::load(&run, Some(3), Device::Cpu).err().unwrap();
    assert!(
        missing.to_string().contains("no checkpoint of step 3")
            && missing.to_string().contains("steps: 2, 4"),
        "{missing}"
    );
    let predictor = Predictor::load(&run, None, Device::Cpu).unwrap();
    assert_eq!(predictor.step, 4);
    let dataset = data::Dataset::open(&data).unwrap();
    let all = Predictor::views(&dataset, None).unwrap();
    let mut done = 0;
    let predicted = predictor
        .predict_session(&dataset, 1, &all, 5, None, &mut |n| done = n)
        .unwrap();
    let points = &predicted.positions;
    assert_eq!(done, 12);
    assert_eq!(points.len(), 12 * 4);
    assert!(points.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(predicted.confidence.len(), points.len());
    let stopped = predictor.predict_session(
        &dataset,
        1,
        &all,
        5,
        Some(&AtomicBool::new(true)),
        &mut |_| {},
    );
    assert!(matches!(stopped, Err(model::PredictError::Interrupted)));
    assert!(predicted.confidence.iter().all(|&c| c > 0.0 && c <= 1.0));
    let names: Vec<String> = dataset.rig.names()[..2]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let two = Predictor::views(&dataset, Some(&names)).unwrap();
    let from_two = predictor
        .predict_session(&dataset, 1, &two, 12, None, &mut |_| {})
        .unwrap();
    assert_eq!(from_two.positions.len(), points.len());
    let one = Predictor::views(&dataset, Some(&names[..1]));
    assert!(one
        .expect_err("one camera is refused")
        .to_string()
        .contains("2 cameras"));
    let unknown = Predictor::views(&dataset, Some(&["nope".to_string(), names[0].clone()]));
    assert!(unknown
        .expect_err("unknown camera")
        .to_string()
        .contains("nope"));
    assert!(predictor.skeleton().len() <= 6);
}

#[test]
fn fewer_than_two_cameras_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    edit(&data.join("calibration/calibration.toml"), |text| {
        // Keep the first camera's table only.
        let second = text
            .match_indices("\n[cam_")
            .next()
            .map(|(i, _)| i)
            .unwrap();
        text[..second].to_string() + "\n"
    });
    let message = start_error(&data, &dir.path().join("run"));
    assert!(message.contains("2 cameras"), "{message}");
}

#[test]
fn frames_of_different_sizes_across_views_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let dataset = data::Dataset::open(&data).unwrap();
    let (session, camera) = (
        &dataset.sessions[0].name,
        dataset.rig.names()[1].to_string(),
    );
    // A middle frame of one view at another size (the dataset checks first and last frames).
    let frame =
        data::project::frame_dir(&data, session, &camera).join(data::project::frame_file_name(5));
    image::RgbImage::new(48, 40).save(&frame).unwrap();
    let message = start_error(&data, &dir.path().join("run"));
    assert!(
        message.contains(&camera) && message.contains("48, 40"),
        "{message}"
    );
}

#[test]
fn a_cube_no_camera_sees_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    edit(&data.join("config.toml"), |text| {
        let start = text.find("cube_centre").unwrap();
        let end = start + text[start..].find('\n').unwrap();
        format!(
            "{}cube_centre = [0.0, 0.0, 1e7]{}",
            &text[..start],
            &text[end..]
        )
    });
    let message = start_error(&data, &dir.path().join("run"));
    assert!(message.contains("cube"), "{message}");
}

#[test]
fn a_nan_in_a_camera_matrix_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    // The first matrix entry (fx of the first camera) becomes nan.
    edit(&data.join("calibration/calibration.toml"), |text| {
        let start = text.find("matrix = [[").unwrap() + "matrix = [[".len();
        let end = start + text[start..].find(',').unwrap();
        format!("{}nan{}", &text[..start], &text[end..])
    });
    let message = start_error(&data, &dir.path().join("run"));
    assert!(
        message.to_lowercase().contains("nan") || message.contains("finite"),
        "{message}"
    );
}

/// The learned skeleton of a tiny run of `steps` steps whose edges all start at raw -30
/// (softplus gradient ~1e-13: they cannot come back by themselves), with `extra` overrides.
fn skeleton_of_faded_start(extra: &[&str]) -> Vec<model::predict::LearnedEdge> {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let run = dir.path().join("run");
    let mut overrides = common::tiny_overrides(2, 2);
    overrides.push("model.edge_init={constant=-30.0}".into());
    overrides.extend(extra.iter().map(|s| s.to_string()));
    let preset = preset::Preset::resolve("cpu-small", None, &overrides).unwrap();
    let mut trainer = start_run(&data, &run, preset);
    trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap();
    Predictor::load(&run, None, Device::Cpu).unwrap().skeleton()
}

#[test]
fn the_edge_floor_keeps_every_keypoint_drawn() {
    assert!(
        skeleton_of_faded_start(&[]).is_empty(),
        "without the floor, edges at raw -30 stay inactive"
    );
    let skeleton = skeleton_of_faded_start(&["train.strongest_edge_floor=0.5"]);
    let floor = (1.0 + 0.5f64.exp()).ln();
    for keypoint in 0..4 {
        let strongest = skeleton
            .iter()
            .filter(|edge| edge.pair.contains(&keypoint))
            .map(|edge| edge.weight)
            .fold(0.0, f64::max);
        assert!(
            strongest >= floor - 1e-6,
            "keypoint {keypoint}: strongest edge {strongest}, floor {floor} ({skeleton:?})"
        );
    }
}

#[test]
fn the_silhouette_loss_trains_and_is_logged() {
    let dir = tempfile::tempdir().unwrap();
    let data = common::tiny_dataset_with(dir.path(), 3, [64, 64]);
    let run = dir.path().join("run");
    let mut overrides = common::tiny_overrides(3, 3);
    overrides.push("model.input_size=64".into());
    overrides.push("loss.w_silhouette=10.0".into());
    let preset = preset::Preset::resolve("cpu-small", None, &overrides).unwrap();
    let mut trainer = start_run(&data, &run, preset);
    let mut seen = Vec::new();
    let end = trainer
        .run(&AtomicBool::new(false), &mut |m| seen.push(m.clone()))
        .unwrap();
    assert_eq!(end, RunEnd::Finished);
    assert_eq!(seen.len(), 3);
    common::assert_total_is_recon_plus_silhouette(&seen, 10.0);
    assert!(
        seen.iter().any(|m| m.silhouette > 0.0),
        "no keypoint was ever off the silhouette: {seen:?}"
    );
    let logged = metrics::read(&run.join("metrics.jsonl")).unwrap();
    assert_eq!(logged, seen);
}

#[test]
fn the_baselines_train_log_their_terms_and_predict() {
    for (lifting, maps) in [("triangulation", 4), ("depth", 5)] {
        let dir = tempfile::tempdir().unwrap();
        let data = tiny_dataset(dir.path());
        let run = dir.path().join("run");
        let mut overrides = tiny_overrides(6, 3);
        overrides.push(format!("model.lifting=\"{lifting}\""));
        overrides.push(format!("model.heatmap_channels={maps}"));
        let preset = preset::Preset::resolve("cpu-small", None, &overrides).unwrap();
        let mut trainer = start_run(&data, &run, preset);
        assert_eq!(
            trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap(),
            RunEnd::Finished
        );
        let log = metrics::read(&run.join("metrics.jsonl")).unwrap();
        assert_eq!(log.len(), 6);
        for m in &log {
            assert!(m.total.is_finite() && m.recon > 0.0);
            if lifting == "depth" {
                assert!(m.consistency > 0.0 && m.reprojection == 0.0);
            } else {
                assert!(m.projected_recon > 0.0 && m.reprojection > 0.0);
            }
            if !m.constraints {
                assert_eq!(
                    m.total, m.recon,
                    "before the curriculum, the detections' only"
                );
            }
        }
        assert!(log.iter().any(|m| m.constraints && m.total > m.recon));
        let predictor = Predictor::load(&run, None, Device::Cpu).unwrap();
        let dataset = data::Dataset::open(&data).unwrap();
        let all = Predictor::views(&dataset, None).unwrap();
        let predicted = predictor
            .predict_session(&dataset, 1, &all, 5, None, &mut |_| {})
            .unwrap();
        assert_eq!(predicted.positions.len(), 12 * 4);
        assert!(predicted.positions.iter().flatten().all(|v| v.is_finite()));
        assert!(predicted.confidence.iter().all(|&c| c > 0.0 && c <= 1.0));
    }
}

#[test]
fn the_stopping_rule_ends_a_run_once_its_keypoints_settle() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let run = dir.path().join("run");
    // A threshold no movement reaches: the run settles at the second checkpoint after the
    // constraints come on (step 2.5), the first having nothing to compare with.
    let mut overrides = tiny_overrides(20, 2);
    overrides.push("train.settle_percent=1e9".into());
    let preset = Preset::resolve("cpu-small", None, &overrides).unwrap();
    let mut trainer = start_run(&data, &run, preset);
    let end = trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap();
    assert_eq!(end, RunEnd::Settled);
    assert_eq!(trainer.step(), 6);
    let record = trainer.settling_record();
    assert_eq!(
        record.iter().map(|r| r.0).collect::<Vec<_>>(),
        vec![2, 4, 6]
    );
    assert!(record[0].1.is_none());
    assert!(record[1..]
        .iter()
        .all(|r| r.1.is_some_and(|m| m.is_finite() && m > 0.0)));
    assert_eq!(Predictor::load(&run, None, Device::Cpu).unwrap().step, 6);

    let mut refused = tiny_overrides(20, 2);
    refused.push("train.settle_percent=-1".into());
    let error = Preset::resolve("cpu-small", None, &refused).unwrap_err();
    assert!(error.to_string().contains("settle_percent"), "{error}");
}
