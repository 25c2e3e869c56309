//! Timing of the evaluation on 100,000 frames of 20 joints (a benchmark, never a test):
//! `cargo run --release -p bkind3d-eval --example bench_evaluate`.

use eval::metrics::score;
use eval::{evaluate, EvaluationOptions, PoseSequence, SessionPoses};
use std::time::Instant;

const FRAMES: usize = 100_000;
const JOINTS: usize = 20;
const REPEATS: usize = 5;

/// A deterministic pseudo-random stream in [-1, 1).
fn stream(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        2.0 * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// A wandering body of `JOINTS` joints (the same template in every session) and a noisy,
/// mixed image of it as the prediction.
fn session(name: &str, seed: u64) -> SessionPoses {
    let mut template_random = stream(7);
    let template: Vec<[f64; 3]> = (0..JOINTS)
        .map(|_| {
            [
                100.0 * template_random(),
                100.0 * template_random(),
                100.0 * template_random(),
            ]
        })
        .collect();
    let mut random = stream(seed);
    let frequencies: Vec<f64> = (0..3 * JOINTS).map(|_| 1.0 + random()).collect();
    let mut truth = Vec::with_capacity(FRAMES * JOINTS);
    let mut prediction = Vec::with_capacity(FRAMES * JOINTS);
    for t in 0..FRAMES {
        let phase = t as f64 * 0.01;
        let centre = [500.0 * phase.sin(), 300.0 * phase.cos(), 50.0];
        for (j, p) in template.iter().enumerate() {
            let wiggle = |k: usize| 10.0 * (phase * frequencies[3 * j + k] + k as f64).sin();
            let g = [
                p[0] + centre[0] + wiggle(0),
                p[1] + centre[1] + wiggle(1),
                p[2] + centre[2] + wiggle(2),
            ];
            truth.push(g);
            prediction.push([
                0.8 * g[1] + random(),
                g[0] - 0.3 * g[2] + random(),
                g[2] + random(),
            ]);
        }
    }
    let frames: Vec<usize> = (0..FRAMES).collect();
    SessionPoses {
        name: name.to_string(),
        truth: PoseSequence::new(PoseSequence::keypoint_names(JOINTS), frames.clone(), truth)
            .expect("consistent shapes"),
        prediction: PoseSequence::new(PoseSequence::keypoint_names(JOINTS), frames, prediction)
            .expect("consistent shapes"),
    }
}

/// CPU seconds (user + system) this process has used, from /proc (Linux; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesized command name: utime and stime are the 12th and 13th.
    let after_name = stat.rsplit(')').next().unwrap_or("");
    let ticks: f64 = after_name
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse::<f64>().ok())
        .sum();
    ticks / 100.0
}

/// Median wall-clock and CPU seconds of `REPEATS` runs.
fn median_seconds(mut run: impl FnMut()) -> (f64, f64) {
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..REPEATS {
        let (start, cpu_start) = (Instant::now(), cpu_seconds());
        run();
        wall.push(start.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - cpu_start);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[REPEATS / 2], cpu[REPEATS / 2])
}

fn main() {
    let train = [session("train", 1)];
    let test = [session("test", 2)];
    let (pred, truth) = (&test[0].prediction.positions, &test[0].truth.positions);
    let (wall, cpu) = median_seconds(|| {
        std::hint::black_box(score(pred, truth, JOINTS));
    });
    println!(
        "metrics (4 measures, per joint) on {FRAMES} frames x {JOINTS} joints: \
         {wall:.3} s wall, {cpu:.2} s CPU"
    );
    let options = EvaluationOptions::default();
    let mut report = None;
    let (wall, cpu) =
        median_seconds(|| report = Some(evaluate(&train, &test, &options).expect("valid")));
    println!(
        "evaluate (linear fits on {FRAMES} train frames; model, centroid and truth rows on \
         {FRAMES} test frames): {wall:.3} s wall, {cpu:.2} s CPU"
    );
    if let Some(report) = report {
        println!("{report}");
    }
    println!(
        "median of {REPEATS} runs, {} rayon threads",
        rayon::current_num_threads()
    );
}
