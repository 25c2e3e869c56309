//! Shared by the training tests: a tiny synthetic dataset from the synth crate's generator
//! and a tiny preset (32 px, J = 4, B = 8) so that a step takes well under a second on CPU.

#![allow(dead_code)]

use data::OpenOptions;
use model::{predict_run, PredictRun, Predicted, Trainer};
use preset::Preset;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use tch::Device;

/// Generates a tiny rodent dataset (2 sessions of 12 frames, 3 cameras, 32x32 PNG) in
/// `dir/data` and returns its path.
pub fn tiny_dataset(dir: &Path) -> PathBuf {
    tiny_dataset_with(dir, 3, [32, 32])
}

/// A tiny dataset with `cameras` cameras of `size` pixels.
pub fn tiny_dataset_with(dir: &Path, cameras: usize, size: [u32; 2]) -> PathBuf {
    let root = dir.join("data");
    let config = synth::SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(12),
        cameras,
        size,
        seed: 3,
        ..synth::SynthConfig::default()
    };
    synth::generate(&config, &root, false, &|_, _| {}).expect("tiny dataset");
    root
}

/// `key=value` overrides shrinking cpu-small to a tiny network.
pub fn tiny_overrides(steps: u64, checkpoint_every: u64) -> Vec<String> {
    [
        "model.input_size=32",
        "model.head_width=8",
        "model.heatmap_channels=4",
        "model.volume_side=8",
        "model.keypoints=4",
        "model.encoder.small.widths=[4, 8, 8, 8]",
        "model.decoder_widths=[8, 8, 8, 8, 8]",
        "model.v2v.widths=[4, 8]",
        "loss.perceptual_layers=[\"relu1_2\"]",
        "loss.perceptual_weights=[1.0]",
        "train.batch_size=2",
        "train.frame_gap.frames=2",
        "train.constraints_after_epochs=0.5",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([
        format!("train.steps={steps}"),
        format!("train.checkpoint_every={checkpoint_every}"),
    ])
    .collect()
}

/// The tiny preset.
pub fn tiny_preset(steps: u64, checkpoint_every: u64) -> Preset {
    Preset::resolve("cpu-small", None, &tiny_overrides(steps, checkpoint_every))
        .expect("tiny preset")
}

/// A new run in `run` on `data` with `preset`, its frame store beside it.
pub fn start_run(data: &Path, run: &Path, preset: Preset) -> Trainer {
    Trainer::start(
        data,
        &OpenOptions::default(),
        preset,
        Device::Cpu,
        run,
        &frames_dir(run),
        &mut quiet,
    )
    .unwrap()
}

/// No progress reporting.
pub fn quiet(_: usize, _: usize) {}

/// The frame-store folder of a test whose run is `run` (beside it, so each test has its own).
pub fn frames_dir(run: &Path) -> PathBuf {
    run.with_extension("frames")
}

/// Trains the tiny `cpu-small` network with `model.cube = "subject"` on `data` for `steps`
/// steps into `run`, then predicts every session with it.
pub fn train_and_predict_subject(
    data: &Path,
    run: &Path,
    steps: u64,
    checkpoint_every: u64,
) -> Predicted {
    let mut overrides = tiny_overrides(steps, checkpoint_every);
    overrides.push("model.cube=\"subject\"".into());
    let preset = Preset::resolve("cpu-small", None, &overrides).unwrap();
    let mut trainer = start_run(data, run, preset);
    trainer.run(&AtomicBool::new(false), &mut |_| {}).unwrap();
    drop(trainer);
    let request = PredictRun {
        run: run.to_path_buf(),
        step: None,
        data: None,
        data_options: None,
        cameras: None,
        out: None,
        batch_size: 8,
        stop: None,
    };
    predict_run(&request, Device::Cpu, &mut |_, _, _| {}, &mut quiet).unwrap()
}

/// Every step's total loss is its reconstruction plus `weight` times its silhouette term
/// (no other term active yet), and that term is a finite, non-negative number.
pub fn assert_total_is_recon_plus_silhouette(seen: &[run::StepMetrics], weight: f64) {
    for m in seen {
        assert!(m.silhouette.is_finite() && m.silhouette >= 0.0, "{m:?}");
        let recon_and_silhouette = m.recon + weight * m.silhouette;
        assert!(
            (m.total - recon_and_silhouette).abs() < 1e-3 * m.total.max(1.0),
            "{m:?}"
        );
    }
}
