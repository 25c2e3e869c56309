//! The report of a run folder: loss curves from `metrics.jsonl`, the predictions (`bkind3d
//! predict`) over the dataset's frames next to the true joints, the learned skeleton, the
//! metrics of the paper's protocol, the label-free quality figures of `bkind3d check`, and
//! optionally an mp4 of the overlays; what is missing is noted on the page with the command
//! that makes it.

mod frames;
mod label_free;

pub use label_free::label_free_quality;

use crate::error::ReportError;
use crate::page::plots::Curve;
use crate::page::{write_report, ReportInput, WrittenReport};
use crate::score::score_dataset;
use data::{Dataset, OpenOptions};
use eval::{EvaluationOptions, PoseSequence};
use predictions::{Manifest, SessionKeypoints};
use run::{metrics, RunConfig, RunPaths, StepMetrics};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Frames sampled per shown session for the label-free quality figures, by default: fewer
/// than `bkind3d check`'s, so that the report stays quick.
pub const DEFAULT_QUALITY_FRAMES: usize = 100;

/// What to report and where.
#[derive(Clone, Debug)]
pub struct RunReportOptions {
    /// The run folder.
    pub run: PathBuf,
    /// The dataset (default: the one the predictions were made on, else the one the run was
    /// trained on).
    pub data: Option<PathBuf>,
    /// How to open it (default: as the run was trained).
    pub data_options: Option<OpenOptions>,
    /// The page's folder (default: `RUN/report`).
    pub out: Option<PathBuf>,
    /// The predictions folder (default: `RUN/predictions`).
    pub predictions: Option<PathBuf>,
    /// Test frames overlaid on every camera.
    pub frames: usize,
    /// Frames sampled per shown session for the label-free quality figures (0: none).
    pub quality_frames: usize,
    /// Also encode every frame of the first shown session as `overlay.mp4`.
    pub video: bool,
    /// When set (a signal handler's flag), the work stops at the next frame and nothing is
    /// written ([`ReportError::Interrupted`]).
    pub stop: Option<&'static AtomicBool>,
}

/// What was written, and the notes the page carries.
#[derive(Clone, Debug)]
pub struct RunReportSummary {
    /// The page and its pictures.
    pub written: WrittenReport,
    /// What is missing and how to produce it.
    pub notes: Vec<String>,
}

/// A loss term's value in one step's record.
type Term = fn(&StepMetrics) -> f64;

/// The loss terms of `metrics.jsonl`, in the order shown.
const TERMS: [(&str, Term); 8] = [
    ("total", |m| m.total),
    ("reconstruction", |m| m.recon),
    ("perceptual", |m| m.perceptual),
    ("pixel", |m| m.pixel),
    ("separation", |m| m.separation),
    ("length", |m| m.length),
    ("silhouette", |m| m.silhouette),
    ("gradient norm", |m| m.grad_norm),
];

/// Writes the report page of the run `options.run`.
pub fn write_run_report(options: &RunReportOptions) -> Result<RunReportSummary, ReportError> {
    let run = &options.run;
    let paths = RunPaths::new(run);
    let config = RunConfig::read(run)?;
    let out = options.out.clone().unwrap_or_else(|| paths.report.clone());
    crate::page::adopt_unmarked(&out)?;
    files::output::check_replaceable(&out, crate::page::REPORT)?;
    let predictions = options
        .predictions
        .clone()
        .unwrap_or_else(|| paths.predictions.clone());
    let data = options
        .data
        .clone()
        .or_else(|| Manifest::dataset_of(&predictions));
    let source = config.dataset(data.as_deref(), options.data_options.as_ref());
    let data_root = source.path;
    let mut input = ReportInput {
        title: format!("bkind3d report: {}", run.display()),
        facts: vec![
            ("run".into(), run.display().to_string()),
            ("preset".into(), config.preset.name.clone()),
            ("dataset".into(), data_root.display().to_string()),
            ("predictions".into(), predictions.display().to_string()),
        ],
        ..ReportInput::default()
    };
    let steps = loss_curves(&paths.metrics, &mut input);
    input.facts.push(("steps logged".into(), steps.to_string()));
    match source.open() {
        Ok(mut dataset) => {
            input.notes.append(&mut dataset.warnings);
            add_predictions(&dataset, &predictions, run, options, &out, &mut input)?
        }
        Err(e) => input.notes.push(format!(
            "dataset {} does not open ({e}): no overlays, no evaluation; pass --data DIR",
            data_root.display()
        )),
    }
    if stopped(options) {
        return Err(ReportError::Interrupted);
    }
    let written = write_report(&out, &input)?;
    Ok(RunReportSummary {
        written,
        notes: input.notes,
    })
}

/// Adds the skeleton, the metrics, the overlays and the video from the predictions folder.
fn add_predictions(
    dataset: &Dataset,
    folder: &Path,
    run: &Path,
    options: &RunReportOptions,
    out: &Path,
    input: &mut ReportInput,
) -> Result<(), ReportError> {
    if let Ok(manifest) = Manifest::read(folder) {
        input.facts.push((
            "predicted with".into(),
            format!(
                "{} (step {}), cameras {}",
                manifest.weights.display(),
                manifest.step,
                manifest.cameras.join(",")
            ),
        ));
    }
    let predicted = read_predictions(dataset, folder, run, &mut input.notes)?;
    if let Some(first) = predicted.iter().flatten().next() {
        input.edge_weights = Some(edge_matrix(first));
        input.edges = first.drawn_edges();
    }
    let poses: Vec<(String, PoseSequence)> = dataset
        .sessions
        .iter()
        .zip(&predicted)
        .filter_map(|(s, p)| Some((s.name.clone(), p.as_ref()?.poses.clone())))
        .collect();
    match score_dataset(dataset, &poses, &EvaluationOptions::default()) {
        Ok(evaluation) => input.evaluation = Some(evaluation),
        Err(e) => input.notes.push(format!("no metrics: {e}")),
    }
    if options.quality_frames > 0 {
        let stop = || stopped(options);
        match label_free::label_free_quality(dataset, &predicted, options.quality_frames, &stop) {
            Ok(quality) => input.quality = quality,
            Err(e) => input
                .notes
                .push(format!("no label-free quality figures: {e}")),
        }
    }
    frames::disk_need(dataset, &predicted, options.frames, options.video, out)
        .check()
        .map_err(files::OutputError::from)?;
    frames::add_frames(dataset, &predicted, options.frames, input);
    if options.video {
        let stop = || stopped(options);
        input.video = frames::make_video(dataset, &predicted, &input.edges, out, &stop)?;
    }
    Ok(())
}

/// True once the caller asked to stop.
fn stopped(options: &RunReportOptions) -> bool {
    options.stop.is_some_and(|s| s.load(Ordering::SeqCst))
}

/// Adds one curve per loss term; returns the steps logged.
fn loss_curves(path: &Path, input: &mut ReportInput) -> usize {
    match metrics::read(path) {
        Ok(records) if !records.is_empty() => {
            input.curves = TERMS
                .iter()
                .map(|(name, value)| Curve {
                    name: name.to_string(),
                    points: records.iter().map(|m| (m.step as f64, value(m))).collect(),
                })
                .collect();
            records.len()
        }
        Ok(_) => {
            input
                .notes
                .push(format!("{} is empty: no loss curves yet", path.display()));
            0
        }
        Err(e) => {
            input
                .notes
                .push(format!("{}: {e}: no loss curves", path.display()));
            0
        }
    }
}

/// The predicted keypoints of every session (order of `dataset.sessions`), `None` where the
/// folder has none (noted, with the command that makes them).
fn read_predictions(
    dataset: &Dataset,
    folder: &Path,
    run: &Path,
    notes: &mut Vec<String>,
) -> Result<Vec<Option<SessionKeypoints>>, ReportError> {
    let mut missing = Vec::new();
    let mut predicted = Vec::new();
    for session in &dataset.sessions {
        let keypoints = predictions::read_session(folder, &session.name)?;
        if keypoints.is_none() {
            missing.push(session.name.clone());
        }
        predicted.push(keypoints);
    }
    if !missing.is_empty() {
        notes.push(format!(
            "no predictions for session(s) {} in {}: run `bkind3d predict --run {}` to add \
             the overlays, 3D views, edge weights and metrics",
            missing.join(", "),
            folder.display(),
            run.display()
        ));
    }
    Ok(predicted)
}

/// The symmetric `[K, K]` matrix of the learned edge weights (0 where inactive).
fn edge_matrix(keypoints: &SessionKeypoints) -> Vec<Vec<f64>> {
    let k = keypoints.poses.num_joints();
    let mut matrix = vec![vec![0.0; k]; k];
    for (&[a, b], &w) in keypoints.edges.iter().zip(&keypoints.edge_weights) {
        if a < k && b < k {
            matrix[a][b] = w;
            matrix[b][a] = w;
        }
    }
    matrix
}
