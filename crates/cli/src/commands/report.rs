//! `bkind3d report`: an HTML page with PNGs for a run (loss curves, keypoints and skeleton over
//! every camera next to the true joints, 3D views, edge weights, per-joint errors, metrics),
//! from the run's `metrics.jsonl`, its predictions (`bkind3d predict`) and the dataset;
//! `--video` adds an mp4 of the overlays through `ffmpeg`.

use super::data_args::DataArgs;
use super::evaluate::score_dataset;
use anyhow::{Context, Result};
use data::dataset::Dataset;
use eval::formats::{read_keypoint_archive, KeypointArchive};
use eval::report_page::overlay::ViewOverlay;
use eval::report_page::plots::{Curve, Pose3dView};
use eval::report_page::{frame_strip, video, write_report, FrameSet, ReportInput};
use eval::{EvaluationOptions, PoseSequence, Report};
use geometry::nalgebra::Point3;
use model::train::metrics::{self, StepMetrics};
use model::train::run_dir::{RunConfig, RunPaths};
use std::path::{Path, PathBuf};

/// Arguments of `bkind3d report`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    pub run: PathBuf,
    /// Dataset (default: the one the run was trained on).
    #[arg(long)]
    pub data: Option<PathBuf>,
    #[command(flatten)]
    pub data_args: DataArgs,
    /// Output folder (default: RUN/report).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Predictions folder written by `bkind3d predict` (default: RUN/predictions).
    #[arg(long)]
    pub predictions: Option<PathBuf>,
    /// Test frames overlaid on every camera.
    #[arg(long, default_value_t = 3)]
    pub frames: usize,
    /// Also write overlay.mp4: every frame of the first test session (needs `ffmpeg`).
    #[arg(long)]
    pub video: bool,
}

/// A loss term's value in one step's record.
type Term = fn(&StepMetrics) -> f64;

/// The loss terms of `metrics.jsonl`, in the order shown.
const TERMS: [(&str, Term); 7] = [
    ("total", |m| m.total),
    ("reconstruction", |m| m.recon),
    ("perceptual", |m| m.perceptual),
    ("pixel", |m| m.pixel),
    ("separation", |m| m.separation),
    ("length", |m| m.length),
    ("gradient norm", |m| m.grad_norm),
];

/// Runs `bkind3d report`.
pub fn run(args: Args) -> Result<()> {
    let paths = RunPaths::new(&args.run);
    let config = RunConfig::read(&args.run)
        .with_context(|| format!("{} is not a run folder", args.run.display()))?;
    let out = args.out.clone().unwrap_or_else(|| args.run.join("report"));
    let predictions = args
        .predictions
        .clone()
        .unwrap_or_else(|| args.run.join("predictions"));
    let data_root = args.data.clone().unwrap_or_else(|| config.data.clone());
    let mut input = ReportInput {
        title: format!("bkind3d report: {}", args.run.display()),
        facts: vec![
            ("run".into(), args.run.display().to_string()),
            ("preset".into(), config.preset.name.clone()),
            ("dataset".into(), data_root.display().to_string()),
            ("predictions".into(), predictions.display().to_string()),
        ],
        ..ReportInput::default()
    };
    let steps = loss_curves(&paths.metrics, &mut input);
    input.facts.push(("steps logged".into(), steps.to_string()));
    let options = args.data_args.apply(&config.data_options);
    let dataset = match Dataset::open_with(&data_root, &options) {
        Ok(dataset) => Some(dataset),
        Err(e) => {
            input.notes.push(format!(
                "dataset {} does not open ({e}): no overlays, no evaluation; pass --data DIR",
                data_root.display()
            ));
            None
        }
    };
    if let Some(dataset) = &dataset {
        let archives = read_predictions(dataset, &predictions, &args.run, &mut input)?;
        if let Some(first) = archives.iter().flatten().next() {
            input.edge_weights = Some(edge_matrix(first));
            input.edges = drawn_edges(first);
        }
        input.evaluation = score(dataset, &archives, &mut input.notes);
        add_frames(dataset, &archives, args.frames, &mut input);
        if args.video {
            input.video = make_video(dataset, &archives, &input, &out)?;
        }
    }
    let written = write_report(&out, &input)?;
    for note in &input.notes {
        eprintln!("note: {note}");
    }
    eprintln!(
        "wrote {} with {} picture(s)",
        written.index.display(),
        written.images.len()
    );
    Ok(())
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

/// The predicted keypoints of every session (rig order of `dataset.sessions`), `None` where
/// the file is missing (noted, with the command that makes it).
fn read_predictions(
    dataset: &Dataset,
    folder: &Path,
    run: &Path,
    input: &mut ReportInput,
) -> Result<Vec<Option<KeypointArchive>>> {
    let mut missing = Vec::new();
    let mut archives = Vec::new();
    for session in &dataset.sessions {
        let path = folder.join(format!("{}.npz", session.name));
        if path.is_file() {
            archives.push(Some(read_keypoint_archive(&path)?));
        } else {
            missing.push(session.name.clone());
            archives.push(None);
        }
    }
    if !missing.is_empty() {
        input.notes.push(format!(
            "no predictions for session(s) {} in {}: run `bkind3d predict --run {}` to add \
             the overlays, 3D views, edge weights and metrics",
            missing.join(", "),
            folder.display(),
            run.display()
        ));
    }
    Ok(archives)
}

/// The symmetric `[K, K]` matrix of the learned edge weights (0 where inactive).
fn edge_matrix(archive: &KeypointArchive) -> Vec<Vec<f64>> {
    let k = archive.keypoints.num_joints();
    let mut matrix = vec![vec![0.0; k]; k];
    for (&[a, b], &w) in archive.edges.iter().zip(&archive.edge_weights) {
        if a < k && b < k {
            matrix[a][b] = w;
            matrix[b][a] = w;
        }
    }
    matrix
}

/// The edges with weights divided by the largest.
fn drawn_edges(archive: &KeypointArchive) -> Vec<([usize; 2], f64)> {
    let max = archive.edge_weights.iter().copied().fold(0.0f64, f64::max);
    archive
        .edges
        .iter()
        .zip(&archive.edge_weights)
        .map(|(&pair, &w)| (pair, if max > 0.0 { w / max } else { 1.0 }))
        .collect()
}

/// The paper's protocol on the dataset's split (linear regressor, fitted on the train
/// sessions), when the split, the ground truth and the predictions are there.
fn score(
    dataset: &Dataset,
    archives: &[Option<KeypointArchive>],
    notes: &mut Vec<String>,
) -> Option<Report> {
    let poses: Vec<(String, PoseSequence)> = dataset
        .sessions
        .iter()
        .zip(archives)
        .filter_map(|(session, archive)| {
            Some((session.name.clone(), archive.as_ref()?.keypoints.clone()))
        })
        .collect();
    match score_dataset(dataset, &poses, &EvaluationOptions::default()) {
        Ok(report) => Some(report),
        Err(e) => {
            notes.push(format!("no metrics: {e:#}"));
            None
        }
    }
}

/// The test sessions (all sessions when there is no split) with predictions, as indices.
fn shown_sessions(dataset: &Dataset, archives: &[Option<KeypointArchive>]) -> Vec<usize> {
    let test: Vec<&String> = dataset.split.iter().flat_map(|s| &s.test).collect();
    (0..dataset.sessions.len())
        .filter(|&i| archives[i].is_some())
        .filter(|&i| test.is_empty() || test.contains(&&dataset.sessions[i].name))
        .collect()
}

/// Pixels of `points` in camera `view` (`None` behind it or not finite).
fn project(dataset: &Dataset, view: usize, points: &[[f64; 3]]) -> Vec<Option<[f64; 2]>> {
    let camera = &dataset.rig.cameras()[view];
    points
        .iter()
        .map(|p| {
            let pixel = camera.project(&Point3::from(*p))?;
            (pixel.x.is_finite() && pixel.y.is_finite()).then_some([pixel.x, pixel.y])
        })
        .collect()
}

/// Keypoints `[K]` and true joints `[J]` of frame `t` of session `index`.
fn pose_at(
    dataset: &Dataset,
    archive: &KeypointArchive,
    index: usize,
    t: usize,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let pose_of = |poses: &PoseSequence| {
        poses
            .row_of_frame(t)
            .map(|row| poses.pose(row).to_vec())
            .unwrap_or_default()
    };
    let keypoints = pose_of(&archive.keypoints);
    let truth = dataset.sessions[index]
        .ground_truth
        .as_ref()
        .map(pose_of)
        .unwrap_or_default();
    (keypoints, truth)
}

/// Frame `t` of session `index` over every camera.
fn frame_set(
    dataset: &Dataset,
    archive: &KeypointArchive,
    index: usize,
    t: usize,
) -> Result<FrameSet> {
    let session = &dataset.sessions[index];
    let (keypoints, truth) = pose_at(dataset, archive, index, t);
    let views = (0..dataset.rig.cameras().len())
        .map(|view| {
            Ok(ViewOverlay {
                camera: dataset.rig.cameras()[view].name.clone(),
                frame: session.load_frame(view, t)?,
                keypoints: project(dataset, view, &keypoints),
                truth: project(dataset, view, &truth),
            })
        })
        .collect::<Result<Vec<_>, data::DataError>>()?;
    Ok(FrameSet {
        caption: format!("session {}, frame {t}", session.name),
        views,
    })
}

/// Overlays and 3D views of `count` frames spread over the first shown session.
fn add_frames(
    dataset: &Dataset,
    archives: &[Option<KeypointArchive>],
    count: usize,
    input: &mut ReportInput,
) {
    let Some(&index) = shown_sessions(dataset, archives).first() else {
        return;
    };
    let Some(archive) = archives[index].as_ref() else {
        return;
    };
    let frames = dataset.sessions[index].frame_count;
    let count = count.min(frames);
    for i in 0..count {
        let t = (2 * i + 1) * frames / (2 * count);
        match frame_set(dataset, archive, index, t) {
            Ok(set) => {
                let (keypoints, truth) = pose_at(dataset, archive, index, t);
                let caption = set.caption.clone();
                input.frames.push(set);
                input.poses.push((
                    caption,
                    Pose3dView {
                        keypoints,
                        edges: input.edges.clone(),
                        truth,
                    },
                ));
            }
            Err(e) => input.notes.push(format!("frame {t}: {e:#}")),
        }
    }
}

/// Encodes every frame of the first shown session to a temporary mp4 beside `out`.
fn make_video(
    dataset: &Dataset,
    archives: &[Option<KeypointArchive>],
    input: &ReportInput,
    out: &Path,
) -> Result<Option<PathBuf>> {
    let Some(&index) = shown_sessions(dataset, archives).first() else {
        return Ok(None);
    };
    let Some(archive) = archives[index].as_ref() else {
        return Ok(None);
    };
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    let path = parent.join(format!(".overlay-{}.mp4", std::process::id()));
    let mut failure = None;
    let strips = (0..dataset.sessions[index].frame_count).map_while(|t| {
        match frame_set(dataset, archive, index, t) {
            Ok(set) => Some(frame_strip(&set, &input.edges)),
            Err(e) => {
                failure = Some(e);
                None
            }
        }
    });
    video::write_video(&path, strips, dataset.scene.fps)?;
    if let Some(e) = failure {
        let _ = std::fs::remove_file(&path);
        return Err(e.context("reading frames for the video"));
    }
    Ok(Some(path))
}
