//! Benchmark of a preset on synthetic input (uniform random frames, a ring of cameras):
//! median seconds per training step (forward, losses, backward, both optimizer updates),
//! peak resident memory, inference frame sets per second, and the convolution GFLOP/s
//! those achieve (`crate::flops`).

use crate::loss::{LossState, Losses};
use crate::network::{Bkind3d, FramePair};
use crate::process;
use crate::train::optim::{clip_grad_norm, Optimizer};
use crate::train::setup::parameter_groups;
use crate::volume::cameras::CameraTensors;
use crate::ModelError;
use geometry::nalgebra::{Point3, Vector3};
use geometry::{intrinsics, Camera, Rig};
use preset::Preset;
use serde::Serialize;
use std::time::Instant;
use tch::{nn, Device, Kind, Tensor};

/// How to run a benchmark.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Cameras V of the synthetic ring rig ([`ring_rig`]).
    pub views: usize,
    /// Training batch (multi-view samples per step); `None`: the preset's.
    pub batch: Option<usize>,
    /// Timed training steps, after one untimed warm-up step.
    pub steps: usize,
    /// Frame sets per inference batch; inference is timed over `steps` batches.
    pub inference_batch: usize,
    /// Where the network and the frames live.
    pub device: Device,
}

/// What a benchmark measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Name of the preset benchmarked.
    pub preset: String,
    /// Side H = W of the square network input, pixels.
    pub input_size: u32,
    /// Voxels per cube side B.
    pub volume_side: usize,
    /// Views V per multi-view sample.
    pub views: usize,
    /// Multi-view samples N per training step.
    pub batch: usize,
    /// libtorch intra-op threads.
    pub threads: i32,
    /// The device, as tch writes it (`Cpu`, `Cuda(0)`).
    pub device: String,
    /// Median wall seconds per training step.
    pub step_seconds: f64,
    /// Median process CPU seconds per training step (all threads).
    pub step_cpu_seconds: f64,
    /// Peak resident memory of the process while training, MiB (host memory).
    pub peak_resident_mib: f64,
    /// Convolution GFLOP of one training step (2 per multiply-add, backward included).
    pub step_gflop: f64,
    /// Convolution GFLOP per wall second of a training step (`step_gflop / step_seconds`).
    pub step_gflops: f64,
    /// Frame sets (the V views of one time) per wall second through the keypoint half of the
    /// network (no decoder, no gradients), from the median time of an inference batch.
    pub inference_frame_sets_per_second: f64,
    /// Convolution GFLOP per wall second of inference.
    pub inference_gflops: f64,
}

/// `views` cameras on a circle of `radius` around the origin, 2/3 `radius` up, looking at
/// the origin: 128 x 128 pixels, focal length 110 (a 60-degree view).
pub fn ring_rig(views: usize, radius: f64) -> Result<Rig, ModelError> {
    let cameras = (0..views)
        .map(|i| {
            let angle = i as f64 * 2.0 * std::f64::consts::PI / views as f64;
            Camera::look_at(
                &format!("cam_{i}"),
                [128, 128],
                intrinsics(110.0, 110.0, 63.5, 63.5),
                Point3::new(
                    radius * angle.cos(),
                    radius * angle.sin(),
                    radius * 2.0 / 3.0,
                ),
                Point3::origin(),
                Vector3::z(),
            )
        })
        .collect();
    Ok(Rig::new(cameras)?)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Benchmarks `preset`; `progress(done, total)` after each timed pass.
pub fn run(
    preset: &Preset,
    options: &BenchOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<BenchResult, ModelError> {
    let model = &preset.model;
    model.validate()?;
    let device = options.device;
    let batch = options.batch.unwrap_or(preset.train.batch_size);
    let size = model.input_size as i64;
    process::reset_peak();
    let rig = ring_rig(options.views, 900.0)?;
    let cams = CameraTensors::from_rig(&rig, model.input_size, [0.0; 3], 500.0, device)?;
    tch::manual_seed(0);
    let vs = nn::VarStore::new(device);
    let net = Bkind3d::new(&vs.root(), model);
    let losses = Losses::new(&preset.loss, device)?;
    let mut loss_state = LossState::new(net.edge_pairs().len(), model.keypoints);
    let (network, edges) = parameter_groups(&vs);
    let mut network_optimizer = Optimizer::new(preset.train.optimizer.clone(), network);
    let mut edge_optimizer = Optimizer::new(preset.train.edge_optimizer.clone(), edges);
    let frames = |n: usize| {
        Tensor::rand(
            [n as i64, options.views as i64, 3, size, size],
            (Kind::Float, device),
        )
    };
    let (frames_t, frames_tk) = (frames(batch), frames(batch));
    let total = 2 * options.steps;
    let mut train_step = || {
        network_optimizer.zero_grad();
        edge_optimizer.zero_grad();
        let pair = FramePair {
            t: &frames_t,
            tk: &frames_tk,
            cams_t: &cams,
            cams_tk: &cams,
        };
        losses.backpropagate(&net, &pair, None, true, 1.0, &mut loss_state)?;
        let edges = edge_optimizer.params().filter(|_| preset.train.clip_edges);
        clip_grad_norm(
            network_optimizer.params().chain(edges),
            preset.train.grad_clip,
        );
        network_optimizer.step();
        edge_optimizer.step();
        Ok::<(), ModelError>(())
    };
    let (first, step_macs) = crate::flops::count(&mut train_step);
    first?;
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for done in 0..options.steps {
        let (started, cpu_started) = (Instant::now(), process::cpu_seconds());
        train_step()?;
        wall.push(started.elapsed().as_secs_f64());
        cpu.push(
            process::cpu_seconds()
                .zip(cpu_started)
                .map_or(f64::NAN, |(b, a)| b - a),
        );
        progress(done + 1, total);
    }
    let peak_resident_mib = process::peak_resident_mib().unwrap_or(f64::NAN);
    let sets = frames(options.inference_batch);
    let infer = || {
        tch::no_grad(|| {
            net.keypoints(&sets, &cams, false)
                .keypoints
                .sum(Kind::Float)
        })
    };
    let (_, inference_macs) = crate::flops::count(infer);
    let mut inference = Vec::new();
    for done in 0..options.steps {
        let started = Instant::now();
        let _ = infer().double_value(&[]);
        inference.push(started.elapsed().as_secs_f64());
        progress(options.steps + done + 1, total);
    }
    let step_seconds = median(wall);
    let inference_seconds = median(inference);
    let gflop = |macs: u64| 2.0 * macs as f64 / 1e9;
    Ok(BenchResult {
        preset: preset.name.clone(),
        input_size: model.input_size,
        volume_side: model.volume_side,
        views: options.views,
        batch,
        threads: tch::get_num_threads(),
        device: format!("{device:?}"),
        step_seconds,
        step_cpu_seconds: median(cpu),
        peak_resident_mib,
        step_gflop: gflop(step_macs),
        step_gflops: gflop(step_macs) / step_seconds,
        inference_frame_sets_per_second: options.inference_batch as f64 / inference_seconds,
        inference_gflops: gflop(inference_macs) / inference_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoke_preset_benchmark_reports_positive_figures() {
        let preset = Preset::resolve("smoke", None, &[]).unwrap();
        let options = BenchOptions {
            views: 2,
            batch: Some(1),
            steps: 2,
            inference_batch: 2,
            device: Device::Cpu,
        };
        let mut calls = 0;
        let result = run(&preset, &options, |_, _| calls += 1).unwrap();
        assert_eq!(calls, 4);
        assert_eq!((result.views, result.batch), (2, 1));
        for figure in [
            result.step_seconds,
            result.step_gflop,
            result.step_gflops,
            result.inference_frame_sets_per_second,
            result.inference_gflops,
        ] {
            assert!(figure.is_finite() && figure > 0.0, "{result:?}");
        }
        // A training step runs each convolution at least forward and backward.
        let forward_only = result.inference_gflops * 2.0 / result.inference_frame_sets_per_second;
        assert!(result.step_gflop > 2.0 * forward_only, "{result:?}");
    }
}
