//! `bkind3d demo`: the whole pipeline on the synthetic rodent benchmark (in a 500 mm arena):
//! generate it (if absent), train `cpu-small`, predict every frame, evaluate with the paper's protocol, print
//! the metrics table and write the HTML report. `--quick` is a minute-long smoke run.

use super::data_args::DataArgs;
use super::evaluate::score_dataset;
use super::predict::predict;
use super::train::{parse_device, train};
use anyhow::{Context, Result};
use data::{OpenOptions, SynthConfig};
use eval::EvaluationOptions;
use model::preset::Preset;
use model::train::{RunEnd, Trainer};
use std::path::PathBuf;
use std::time::Instant;

/// Steps timed before the duration estimate (the first one also warms libtorch up).
const TIMED_STEPS: u64 = 3;

/// Arguments of `bkind3d demo`.
#[derive(clap::Args)]
pub struct Args {
    /// A minute-long smoke run: tiny dataset, tiny network, a few steps.
    #[arg(long)]
    pub quick: bool,
    /// Folder for the dataset (`data/`), the run (`run/`) and the evaluation.
    #[arg(long, default_value = "bkind3d-demo")]
    pub out: PathBuf,
    /// cpu, cuda, or auto.
    #[arg(long, default_value = "auto")]
    pub device: String,
}

/// Arena side of the demo's rodent benchmark, mm: half the default 1000 mm, so that the rat
/// spans twice the pixels of cpu-small's 64 px input (in the 1000 mm arena it is ~10 px
/// long, and cpu-small does not localize it within the demo's time).
const DEMO_ARENA_MM: f64 = 500.0;

/// The dataset and the preset of the full demo and of `--quick`.
fn plan(quick: bool) -> (SynthConfig, &'static str) {
    if !quick {
        let synth = SynthConfig {
            arena: Some(DEMO_ARENA_MM),
            ..SynthConfig::default()
        };
        return (synth, "cpu-small");
    }
    let synth = SynthConfig {
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(24),
        cameras: 3,
        size: [64, 64],
        ..SynthConfig::default()
    };
    (synth, "smoke")
}

/// Runs `bkind3d demo`.
pub fn run(args: Args) -> Result<()> {
    let device = parse_device(&args.device)?;
    let (synth, preset) = plan(args.quick);
    let data = args.out.join("data");
    let run = args.out.join("run");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    if !data.join("config.toml").exists() {
        eprintln!(
            "generating the synthetic rodent benchmark in {}",
            data.display()
        );
        let started = Instant::now();
        data::generate(&synth, &data, false, &|_, _| {}).context("generating the benchmark")?;
        eprintln!("generated in {:.0} s", started.elapsed().as_secs_f64());
    }
    let mut trainer = if run.join("final.json").exists() {
        None
    } else if run.join("config.toml").exists() {
        eprintln!("continuing the run in {}", run.display());
        Some(Trainer::resume(
            &run,
            device,
            None,
            &mut super::train::loading_bar(),
        )?)
    } else {
        let preset = Preset::resolve(preset, None, &[])?;
        Some(Trainer::start(
            &data,
            &OpenOptions::default(),
            preset,
            device,
            &run,
            &mut super::train::loading_bar(),
        )?)
    };
    if let Some(trainer) = trainer.as_mut() {
        announce_duration(trainer)?;
        if train(trainer, device)? == RunEnd::Interrupted {
            return Ok(());
        }
    } else {
        eprintln!(
            "{} is trained already; predicting and evaluating",
            run.display()
        );
    }
    let predictions = run.join("predictions");
    let (dataset, poses) = predict(
        &run,
        Some(&data),
        &DataArgs::default(),
        None,
        &predictions,
        device,
    )?;
    let report = score_dataset(&dataset, &poses, &EvaluationOptions::default())?;
    let table = report.to_string();
    println!("{table}");
    let report_path = args.out.join("evaluation.txt");
    std::fs::write(&report_path, &table)
        .with_context(|| format!("writing {}", report_path.display()))?;
    eprintln!("metrics table written to {}", report_path.display());
    super::report::run(super::report::Args {
        run: run.clone(),
        data: Some(data),
        data_args: DataArgs::default(),
        out: None,
        predictions: Some(predictions),
        frames: 3,
        video: false,
    })
}

/// Times the first steps and prints how long training will take.
fn announce_duration(trainer: &mut Trainer) -> Result<()> {
    let remaining = trainer.total_steps().saturating_sub(trainer.step());
    if remaining <= TIMED_STEPS {
        return Ok(());
    }
    let mut seconds = Vec::new();
    for _ in 0..TIMED_STEPS {
        seconds.push(trainer.train_step()?.seconds);
    }
    // The first step pays for libtorch's warm-up; the others are typical.
    let typical = seconds[1..].iter().sum::<f64>() / (seconds.len() - 1) as f64;
    let estimate = typical * (remaining - TIMED_STEPS) as f64;
    eprintln!(
        "training: {remaining} steps at {typical:.2} s/step: about {:.0} min {:.0} s, then prediction and evaluation",
        (estimate / 60.0).floor(),
        estimate % 60.0
    );
    Ok(())
}
