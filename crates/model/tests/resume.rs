//! Exact resume: N steps straight and N/2 + resume + N/2 end with bitwise identical weights
//! and optimizer state on CPU with a fixed seed (with colour augmentation on, whose draws
//! must follow the step, not the process, the forward-motion loss, whose running
//! convention the checkpoint must carry, and the cameras refined, whose corrections and
//! optimizer the checkpoint must carry); a run killed with SIGKILL after its first
//! checkpoint resumes from its last checkpoint and completes; a run started with a relative
//! dataset path reuses its frame store when resumed.
//!
//! libtorch runs some CPU kernels with several threads and may then sum in a different order
//! from run to run; these tests set `tch::set_num_threads(1)` so that the comparison is
//! bitwise. They also train one at a time in this process (`TRAINING`): each step reseeds
//! libtorch's global generator, so a run beside another in the same process would draw
//! from a generator the other reseeded.

mod common;

use common::{frames_dir, quiet, start_run, tiny_dataset, tiny_preset};
use model::checkpoint;
use model::frames::StoreStatus;
use model::train::{RunEnd, Trainer};
use run::metrics;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use tch::{Device, Tensor};

/// Held by every test while it trains in this process.
static TRAINING: Mutex<()> = Mutex::new(());

const STEPS: u64 = 6;

/// The tiny preset of `steps` with colour augmentation, the forward-motion loss and the
/// refinement of the cameras on.
fn jittered_preset(steps: u64) -> preset::Preset {
    let mut preset = tiny_preset(steps, 2);
    preset.loss.w_forward = 1.0;
    preset.train.cameras.refine = true;
    preset.train.colour_jitter = preset::train::ColourJitter {
        brightness: 0.3,
        contrast: 0.3,
        saturation: 0.3,
        hue: 0.05,
    };
    preset
}

fn final_tensors(run: &Path) -> Vec<(String, Tensor)> {
    let mut tensors =
        Tensor::read_safetensors(run.join("final.safetensors")).expect("final weights");
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    tensors
}

/// Starts the tiny run of `data` in `run` and interrupts it after STEPS / 2 steps; the status
/// of its frame store.
fn start_and_stop_halfway(data: &Path, run: &Path) -> StoreStatus {
    let stop = AtomicBool::new(false);
    let mut trainer = start_run(data, run, jittered_preset(STEPS));
    let end = trainer
        .run(&stop, &mut |m| {
            if m.step == STEPS / 2 {
                stop.store(true, Ordering::SeqCst)
            }
        })
        .unwrap();
    assert_eq!(end, RunEnd::Interrupted);
    assert_eq!(trainer.step(), STEPS / 2);
    trainer.frames().1.clone()
}

#[test]
fn interrupted_and_resumed_run_ends_with_the_same_weights() {
    let _alone = TRAINING.lock().unwrap_or_else(|e| e.into_inner());
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());

    let straight = dir.path().join("straight");
    let mut trainer = start_run(&data, &straight, jittered_preset(STEPS));
    assert_eq!(
        trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap(),
        RunEnd::Finished
    );
    drop(trainer);

    let split = dir.path().join("split");
    start_and_stop_halfway(&data, &split);
    assert!(!split.join("final.json").exists());
    let mut second =
        Trainer::resume(&split, Device::Cpu, None, &frames_dir(&split), &mut quiet).unwrap();
    assert_eq!(second.step(), STEPS / 2);
    assert_eq!(
        second.run(&AtomicBool::new(false), &mut |_| {}).unwrap(),
        RunEnd::Finished
    );

    let (a, b) = (final_tensors(&straight), final_tensors(&split));
    assert_eq!(
        a.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        b.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    assert!(a
        .iter()
        .any(|(n, _)| n.starts_with("optimizer/network/exp_avg/")));
    assert!(a.iter().any(|(n, _)| n == "edges.raw"));
    assert!(a
        .iter()
        .any(|(n, _)| n == "optimizer/cameras/exp_avg/cameras.shift"));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(
            x.equal(y),
            "{name} differs between the straight and the resumed run"
        );
    }
    let (log_a, log_b) = (
        metrics::read(&straight.join("metrics.jsonl")).unwrap(),
        metrics::read(&split.join("metrics.jsonl")).unwrap(),
    );
    assert_eq!(log_a.len(), STEPS as usize);
    let losses =
        |log: &[metrics::StepMetrics]| log.iter().map(|m| (m.step, m.total)).collect::<Vec<_>>();
    assert_eq!(losses(&log_a), losses(&log_b));
    assert!(log_a.iter().any(|m| m.constraints) && log_a.iter().any(|m| !m.constraints));
    let sidecar_a = checkpoint::load(&straight.join("final.json"))
        .unwrap()
        .sidecar;
    let sidecar_b = checkpoint::load(&split.join("final.json")).unwrap().sidecar;
    assert_eq!(sidecar_a.length_averages, sidecar_b.length_averages);
    assert!(sidecar_a.length_averages.seen.iter().any(|&s| s));
    assert_eq!(sidecar_a.forward_averages, sidecar_b.forward_averages);
    assert!(sidecar_a.forward_averages.seen);
    assert!(log_a.iter().any(|m| m.constraints && m.forward > 0.0));
    assert_eq!(sidecar_a.optimizer_steps, [STEPS, STEPS]);
    check_refined_cameras(&straight, &data, &sidecar_a.corrected_cameras);
}

/// The refined rig and each camera's change, written at the end of a run that refined its
/// cameras: the first camera as given, the others moved a little, and a prediction with them.
fn check_refined_cameras(run: &Path, data: &Path, corrected: &[String]) {
    let paths = run::RunPaths::new(run);
    let refined = geometry::calib::anipose::read(&paths.refined_calibration).unwrap();
    assert_eq!(
        refined.names(),
        corrected.iter().map(String::as_str).collect::<Vec<_>>()
    );
    let changes: Vec<model::volume::correction::CameraChange> =
        serde_json::from_str(&std::fs::read_to_string(&paths.camera_changes).unwrap()).unwrap();
    assert_eq!(changes.len(), corrected.len());
    assert_eq!(
        (changes[0].rotation_deg, changes[0].centre_moved),
        (0.0, 0.0)
    );
    assert!(changes[1..]
        .iter()
        .all(|c| c.rotation_deg > 0.0 && c.rotation_deg < 1.0 && c.centre_moved > 0.0));
    let predictor = model::Predictor::load(run, None, Device::Cpu).unwrap();
    assert_eq!(predictor.step, STEPS);
    let dataset = data::Dataset::open(data).unwrap();
    let views = model::Predictor::views(&dataset, None).unwrap();
    let predicted = predictor
        .predict_frames(&dataset, 0, 0..2, &views, 2, None, &mut |_| {})
        .unwrap();
    assert!(predicted.positions.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn colour_augmentation_changes_the_frames_the_network_is_trained_on() {
    let _alone = TRAINING.lock().unwrap_or_else(|e| e.into_inner());
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let first_loss = |name: &str, preset: preset::Preset| {
        let run = dir.path().join(name);
        let mut trainer = start_run(&data, &run, preset);
        trainer.train_step().unwrap().recon
    };
    let plain = first_loss("plain", tiny_preset(1, 2));
    let again = first_loss("again", tiny_preset(1, 2));
    let jittered = first_loss("jittered", jittered_preset(1));
    assert_eq!(plain, again);
    assert!(
        (plain - jittered).abs() > 1e-6 * plain.abs(),
        "the same reconstruction loss with and without colour changes: {plain}"
    );
}

/// Child side of the kill test: trains the run named by the environment, never returns in
/// time (many steps), and gets killed.
#[test]
#[ignore = "spawned by killed_run_resumes_from_its_last_checkpoint"]
fn child_training_run() {
    let (Some(data), Some(run)) = (
        std::env::var_os("BKIND3D_CHILD_DATA"),
        std::env::var_os("BKIND3D_CHILD_RUN"),
    ) else {
        return;
    };
    let mut trainer = start_run(Path::new(&data), Path::new(&run), tiny_preset(10_000, 2));
    trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap();
}

#[test]
fn killed_run_resumes_from_its_last_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let data = tiny_dataset(dir.path());
    let run = dir.path().join("killed");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_training_run",
            "--ignored",
            "--test-threads=1",
        ])
        .env("BKIND3D_CHILD_DATA", &data)
        .env("BKIND3D_CHILD_RUN", &run)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn the child run");
    let latest = run.join("checkpoints").join("latest");
    let started = Instant::now();
    while !latest.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the child wrote no checkpoint"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the child exited early"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().expect("SIGKILL the child");
    child.wait().unwrap();

    let _alone = TRAINING.lock().unwrap_or_else(|e| e.into_inner());
    let saved = checkpoint::load(&checkpoint::latest(&run.join("checkpoints")).unwrap()).unwrap();
    let resumed_from = saved.sidecar.step;
    assert!(resumed_from >= 2 && resumed_from.is_multiple_of(2));
    let total = resumed_from + 3;
    let mut trainer = Trainer::resume(
        &run,
        Device::Cpu,
        Some(total),
        &frames_dir(&run),
        &mut quiet,
    )
    .unwrap();
    assert_eq!(trainer.step(), resumed_from);
    assert_eq!(
        trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap(),
        RunEnd::Finished
    );
    assert_eq!(
        checkpoint::load(&run.join("final.json"))
            .unwrap()
            .sidecar
            .step,
        total
    );
    let steps: Vec<u64> = metrics::read(&run.join("metrics.jsonl"))
        .unwrap()
        .iter()
        .map(|m| m.step)
        .collect();
    assert_eq!(
        steps,
        (1..=total).collect::<Vec<_>>(),
        "the log holds each step once"
    );
}

/// `path` (absolute) spelled relative to the current directory, through `..` up to `/`.
fn relative_to_current_dir(path: &Path) -> PathBuf {
    let current = std::env::current_dir().unwrap();
    let mut relative: PathBuf = current.components().skip(1).map(|_| "..").collect();
    relative.push(path.strip_prefix("/").unwrap());
    relative
}

#[test]
fn a_run_started_with_a_relative_data_path_reuses_its_frames_when_resumed() {
    let _alone = TRAINING.lock().unwrap_or_else(|e| e.into_inner());
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let data = relative_to_current_dir(&tiny_dataset(dir.path()));
    assert!(data.is_relative() && data.join("config.toml").exists());
    let run = dir.path().join("run");
    let built = start_and_stop_halfway(&data, &run);
    assert!(matches!(built, StoreStatus::Built(_)));
    let second = Trainer::resume(&run, Device::Cpu, None, &frames_dir(&run), &mut quiet).unwrap();
    assert_eq!(second.frames().1, &StoreStatus::Reused);
}
