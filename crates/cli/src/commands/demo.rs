//! `bkind3d demo`: the whole pipeline on the synthetic rodent benchmark (in a 500 mm arena):
//! generate it (if absent), train `cpu-room`, predict every frame, evaluate with the paper's
//! protocol, print the metrics table and write the HTML report; an interrupted demo continues
//! where it stopped. `--quick` is a minute-long smoke run of the same path (the `smoke`
//! network with the same losses).

use crate::args::{Device, FrameStoreArgs};
use crate::progress;
use crate::training::{announce_duration, train_to_end};
use anyhow::{Context, Result};
use data::OpenOptions;
use eval::EvaluationOptions;
use model::{predict_run, PredictRun, Trainer};
use preset::Preset;
use report::{score_dataset, write_run_report, RunReportOptions};
use run::RunPaths;
use std::path::PathBuf;
use synth::SynthConfig;

/// Steps timed before the duration estimate (the first one also warms libtorch up).
const TIMED_STEPS: u64 = 3;

/// Arena side of the demo's rodent benchmark, mm: half the default 1000 mm, so that the rat
/// spans twice the pixels of cpu-small's 64 px input (where the room cube measured best).
const DEMO_ARENA_MM: f64 = 500.0;

/// Arguments of `bkind3d demo`.
#[derive(clap::Args)]
pub struct Args {
    /// A minute-long smoke run: tiny dataset, tiny network, a few steps.
    #[arg(long)]
    quick: bool,
    /// Folder for the dataset (`data/`), the run (`run/`) and the evaluation.
    #[arg(long, default_value = "bkind3d-demo")]
    out: PathBuf,
    /// Where to train and predict.
    #[arg(long, value_enum, default_value_t)]
    device: Device,
    #[command(flatten)]
    frame_store: FrameStoreArgs,
}

/// The smoke network with the full demo's losses (those `cpu-room` turns on).
const QUICK_OVERRIDES: &[&str] = &["loss.w_silhouette=100.0", "loss.w_forward=10.0"];

/// The dataset, the preset and its overrides of the full demo and of `--quick`.
fn plan(quick: bool) -> (SynthConfig, &'static str, &'static [&'static str]) {
    if !quick {
        let synth = SynthConfig {
            arena: Some(DEMO_ARENA_MM),
            ..SynthConfig::default()
        };
        return (synth, "cpu-room", &[]);
    }
    let synth = SynthConfig {
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(24),
        cameras: 3,
        size: [64, 64],
        ..SynthConfig::default()
    };
    (synth, "smoke", QUICK_OVERRIDES)
}

/// Runs `bkind3d demo`.
pub fn run(args: Args) -> Result<()> {
    let device = args.device.resolve()?;
    let (synth, preset, overrides) = plan(args.quick);
    let data = args.out.join("data");
    let paths = RunPaths::new(&args.out.join("run"));
    if !data.join(data::project::CONFIG).exists() {
        eprintln!(
            "generating the synthetic rodent benchmark in {}",
            data.display()
        );
        synth::generate(&synth, &data, false, &|_, _| {}).context("generating the benchmark")?;
    }
    let frames = args.frame_store.dir();
    let mut loading = progress::callback("storing frames", "frame sets");
    let trainer = if paths.final_sidecar().exists() {
        eprintln!("{} is trained already", paths.root.display());
        None
    } else if paths.config.exists() {
        eprintln!("continuing the run in {}", paths.root.display());
        Some(Trainer::resume(
            &paths.root,
            device,
            None,
            &frames,
            &mut loading,
        )?)
    } else {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let preset = Preset::resolve(preset, None, &overrides)?;
        let options = OpenOptions::default();
        Some(Trainer::start(
            &data,
            &options,
            preset,
            device,
            &paths.root,
            &frames,
            &mut loading,
        )?)
    };
    if let Some(mut trainer) = trainer {
        announce_duration(&mut trainer, TIMED_STEPS)?;
        train_to_end(&mut trainer)?;
    }
    let request = PredictRun {
        run: paths.root.clone(),
        step: None,
        data: Some(data.clone()),
        data_options: None,
        cameras: None,
        out: None,
        batch_size: model::predict::dataset::BATCH,
        stop: Some(crate::interrupt::stop_flag()),
    };
    let predicted = predict_run(
        &request,
        device,
        &mut progress::announce_prediction,
        &mut progress::callback("predicting", "frame sets"),
    )
    .map_err(crate::interrupt::prediction_error)?;
    let evaluation = score_dataset(
        &predicted.dataset,
        &predicted.poses(),
        &EvaluationOptions::default(),
    )?;
    let table = evaluation.to_string();
    println!("{table}");
    let table_path = args.out.join("evaluation.txt");
    files::write_atomic(&table_path, table.as_bytes())?;
    eprintln!("metrics table written to {}", table_path.display());
    let summary = write_run_report(&RunReportOptions {
        run: paths.root.clone(),
        data: Some(data),
        data_options: None,
        out: None,
        predictions: None,
        frames: 3,
        quality_frames: report::DEFAULT_QUALITY_FRAMES,
        video: false,
        stop: Some(crate::interrupt::stop_flag()),
    })?;
    eprintln!("report: {}", summary.written.index.display());
    Ok(())
}
