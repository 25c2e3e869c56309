//! `bkind3d bench`: seconds per training step, peak memory, inference frame sets per second
//! and achieved GFLOP/s of presets on synthetic input, as a Markdown table (and JSON).

use crate::args::Device;
use anyhow::{Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use model::bench::{BenchOptions, BenchResult};
use preset::Preset;
use std::path::PathBuf;

/// Arguments of `bkind3d bench`.
#[derive(Parser)]
pub struct Args {
    /// Presets to measure, in order (repeatable).
    #[arg(long, default_values_t = ["cpu-small".to_string(), "paper".to_string()])]
    preset: Vec<String>,
    /// Override one value of every preset, e.g. --set model.input_size=128 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Camera views per frame set.
    #[arg(long, default_value_t = 4)]
    views: usize,
    /// Multi-view samples per training step (default: each preset's batch size).
    #[arg(long)]
    batch: Option<usize>,
    /// Timed training steps and inference batches (medians are reported).
    #[arg(long, default_value_t = 5)]
    steps: usize,
    /// Frame sets per inference batch.
    #[arg(long, default_value_t = 8)]
    inference_batch: usize,
    /// libtorch intra-op threads (default: libtorch's choice, one per core).
    #[arg(long)]
    threads: Option<i32>,
    /// Where to run.
    #[arg(long, value_enum, default_value_t)]
    device: Device,
    /// Also write the results as a JSON array to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Runs `bkind3d bench`.
pub fn run(args: Args) -> Result<()> {
    if let Some(threads) = args.threads {
        tch::set_num_threads(threads);
    }
    let options = BenchOptions {
        views: args.views,
        batch: args.batch,
        steps: args.steps.max(1),
        inference_batch: args.inference_batch.max(1),
        device: args.device.resolve()?,
    };
    let presets = args
        .preset
        .iter()
        .map(|name| Preset::resolve(name, None, &args.overrides))
        .collect::<Result<Vec<_>, _>>()?;
    let mut results = Vec::new();
    for preset in &presets {
        let bar = ProgressBar::new(2 * options.steps as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} [{elapsed_precise}] {msg}")
                .context("progress bar template")?,
        );
        bar.set_message(format!("{}: training steps, then inference", preset.name));
        let result = model::bench::run(preset, &options, |done, _| bar.set_position(done as u64))
            .with_context(|| format!("benchmark of preset '{}'", preset.name))?;
        bar.finish_and_clear();
        results.push(result);
    }
    print!("{}", table(&results, &args.overrides));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&results)?;
        files::write_atomic(path, text.as_bytes())?;
    }
    Ok(())
}

/// The results as a Markdown table.
fn table(results: &[BenchResult], overrides: &[String]) -> String {
    let mut out = String::new();
    if !overrides.is_empty() {
        out.push_str(&format!("overrides: {}\n\n", overrides.join(" ")));
    }
    out.push_str(
        "| preset | input | cube | views x batch | device, threads | s/step (CPU s) | peak MiB \
         | step GFLOP | GFLOP/s train | inference sets/s | GFLOP/s infer |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        out.push_str(&format!(
            "| {} | {} px | {}^3 | {} x {} | {}, {} | {:.3} ({:.2}) | {:.0} | {:.1} | {:.0} | {:.2} | {:.0} |\n",
            r.preset,
            r.input_size,
            r.volume_side,
            r.views,
            r.batch,
            r.device,
            r.threads,
            r.step_seconds,
            r.step_cpu_seconds,
            r.peak_resident_mib,
            r.step_gflop,
            r.step_gflops,
            r.inference_frame_sets_per_second,
            r.inference_gflops,
        ));
    }
    out
}
