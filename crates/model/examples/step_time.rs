//! Times a training step (forward, losses, backward) of the full network at a preset's size:
//! median of 5 steps after one warm-up, and the process's peak resident memory.
//! `cargo run --release -p bkind3d-model --example step_time -- <preset> <views> <batch>
//! [key.path=value ...]`, e.g. `cpu-small 4 4` or `paper 4 1`. `STEP_THREADS=n` sets the
//! libtorch intra-op threads; `STEP_COUNT=n` the timed steps (default 5). Prints wall time
//! and the process CPU time per step (robust to other load on the machine).

use geometry::nalgebra::{Point3, Vector3};
use geometry::{intrinsics, Camera, Rig};
use model::cameras::CameraTensors;
use model::losses::{LengthAverages, Losses};
use model::net::Bkind3d;
use model::preset::Preset;
use std::time::Instant;
use tch::{nn, Device, Kind, Tensor};

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(str::to_string)
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

/// User + system CPU seconds of this process so far (from /proc/self/stat, 100 Hz ticks).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the ")" of the command name start at field 3 (state); utime and
            // stime are fields 14 and 15.
            let fields: Vec<&str> = s.rsplit(')').next()?.split_whitespace().collect();
            let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
            Some((ticks(11)? + ticks(12)?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn env_number(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if let Ok(threads) = std::env::var("STEP_THREADS") {
        tch::set_num_threads(threads.parse()?);
    }
    let steps = env_number("STEP_COUNT", 5);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cpu-small", String::as_str);
    let views: usize = args.get(1).map_or(Ok(4), |v| v.parse())?;
    let batch: i64 = args.get(2).map_or(Ok(4), |v| v.parse())?;
    let preset = Preset::resolve(name, None, &args[3.min(args.len())..])?;
    preset.model.validate()?;
    let device = Device::cuda_if_available();
    let size = preset.model.input_size as i64;
    let cameras = (0..views)
        .map(|i| {
            let angle = i as f64 * 2.0 * std::f64::consts::PI / views as f64;
            Camera::look_at(
                &format!("cam_{i}"),
                [128, 128],
                intrinsics(110.0, 110.0, 63.5, 63.5),
                Point3::new(900.0 * angle.cos(), 900.0 * angle.sin(), 600.0),
                Point3::origin(),
                Vector3::z(),
            )
        })
        .collect();
    let cams = CameraTensors::from_rig(&Rig::new(cameras)?, size as u32, [0.0; 3], 500.0, device)?;
    tch::manual_seed(0);
    let vs = nn::VarStore::new(device);
    let net = Bkind3d::new(&vs.root(), &preset.model);
    let losses = Losses::new(&preset.loss, device)?;
    let mut lengths = LengthAverages::new(net.edge_pairs().len());
    let shape = [batch, views as i64, 3, size, size];
    let frames_t = Tensor::rand(shape, (Kind::Float, device));
    let frames_tk = Tensor::rand(shape, (Kind::Float, device));
    let (mut times, mut cpu) = (Vec::new(), Vec::new());
    for step in 0..=steps {
        let start = Instant::now();
        let cpu_start = cpu_seconds();
        let out = net.forward_train(&frames_t, &frames_tk, &cams);
        let terms = losses.compute(&out, &frames_t, &frames_tk, true, &mut lengths);
        terms.total.backward();
        let _ = terms.total.double_value(&[]);
        for v in vs.trainable_variables() {
            let _ = v.grad().zero_();
        }
        let seconds = start.elapsed().as_secs_f64();
        let cpu_used = cpu_seconds() - cpu_start;
        println!("step {step}: wall {seconds:.3} s, cpu {cpu_used:.3} s");
        if step > 0 {
            times.push(seconds);
            cpu.push(cpu_used);
        }
    }
    times.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    println!(
        "{name}: views {views}, batch {batch}, {} threads, device {device:?}: median step wall {:.3} s, cpu {:.3} s, peak RSS {:.0} MiB",
        tch::get_num_threads(),
        times[times.len() / 2],
        cpu[cpu.len() / 2],
        peak_rss_mib()
    );
    Ok(())
}
