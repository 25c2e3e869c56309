//! `bkind3d predict`: 3D keypoints for every frame of every session of a dataset with a
//! trained run, from all or some of the cameras, written with `eval::formats`:
//! `<session>.csv` (anipose pose-3d), `<session>.npz`, and `skeleton.toml`.
//!
//! In the pose-3d CSV, `score` is the peak voxel probability of the keypoint's 3D heatmap
//! and `ncams` the number of cameras used; `error` is NaN, because a keypoint comes from
//! the fused 3D volume, with no per-view 2D detection to measure a reprojection error
//! against.

use super::data_args::DataArgs;
use super::train::{check_run, parse_device};
use anyhow::{Context, Result};
use data::dataset::Dataset;
use eval::formats::{
    write_keypoint_archive, write_pose3d_csv, write_skeleton, KeypointArchive, Pose3d, Skeleton,
};
use eval::PoseSequence;
use indicatif::{ProgressBar, ProgressStyle};
use model::predict::Predictor;
use std::path::{Path, PathBuf};

/// Frame sets per forward pass.
const BATCH: usize = 16;

/// Arguments of `bkind3d predict`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folder written by `bkind3d train`.
    #[arg(long)]
    pub run: PathBuf,
    /// Dataset to predict (default: the one the run was trained on).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Cameras to infer from, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    pub cameras: Option<Vec<String>>,
    /// Output folder (default: RUN/predictions).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// cpu, cuda, or auto.
    #[arg(long, default_value = "auto")]
    pub device: String,
    #[command(flatten)]
    pub data_args: DataArgs,
}

/// Runs `bkind3d predict`.
pub fn run(args: Args) -> Result<()> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run.join("predictions"));
    let device = parse_device(&args.device)?;
    let (_, written) = predict(
        &args.run,
        args.data.as_deref(),
        &args.data_args,
        args.cameras.as_deref(),
        &out,
        device,
    )?;
    eprintln!(
        "wrote keypoints of {} session(s) to {}",
        written.len(),
        out.display()
    );
    Ok(())
}

/// Predicts every session of `data` (default: the run's dataset, opened as the run was,
/// with `data_args` laid over) and writes the files to `out`; returns the dataset and the
/// sessions' poses by name.
pub fn predict(
    run: &Path,
    data: Option<&Path>,
    data_args: &DataArgs,
    cameras: Option<&[String]>,
    out: &Path,
    device: tch::Device,
) -> Result<(Dataset, Vec<(String, PoseSequence)>)> {
    check_run(run)?;
    let predictor = Predictor::load(run, device)?;
    let data = data
        .map(Path::to_path_buf)
        .unwrap_or_else(|| predictor.trained_on.clone());
    let options = data_args.apply(&predictor.data_options);
    let dataset = Dataset::open_with(&data, &options)
        .with_context(|| format!("dataset {}", data.display()))?;
    let views = Predictor::views(&dataset, cameras)?;
    eprintln!(
        "predicting with {} (step {}) from cameras {}",
        predictor.weights.display(),
        predictor.step,
        views
            .iter()
            .map(|&v| dataset.rig.cameras()[v].name.as_str())
            .collect::<Vec<_>>()
            .join(",")
    );
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let total: usize = dataset.sessions.iter().map(|s| s.frame_count).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template(
        "{msg} {bar:30} {pos}/{len} frames [{elapsed_precise}<{eta_precise}]",
    )?);
    let names = PoseSequence::keypoint_names(predictor.keypoint_count());
    let rig_cameras: Vec<_> = views
        .iter()
        .map(|&v| dataset.rig.cameras()[v].clone())
        .collect();
    let skeleton = predictor.skeleton();
    let edges: Vec<[usize; 2]> = skeleton.iter().map(|e| e.pair).collect();
    let weights: Vec<f64> = skeleton.iter().map(|e| e.weight).collect();
    let mut results = Vec::new();
    let mut done = 0;
    for (index, session) in dataset.sessions.iter().enumerate() {
        bar.set_message(session.name.clone());
        let keypoints = predictor.predict_session(&dataset, index, &views, BATCH, &mut |n| {
            bar.set_position((done + n) as u64)
        })?;
        done += session.frame_count;
        let poses = PoseSequence::new(
            names.clone(),
            (0..session.frame_count).collect(),
            keypoints.positions,
        )?;
        let cells = poses.positions.len();
        let table = Pose3d {
            poses: poses.clone(),
            error: vec![f64::NAN; cells],
            ncams: vec![views.len() as u32; cells],
            score: keypoints.confidence,
        };
        write_pose3d_csv(&out.join(format!("{}.csv", session.name)), &table)?;
        let archive = KeypointArchive {
            keypoints: poses.clone(),
            edges: edges.clone(),
            edge_weights: weights.clone(),
            cameras: rig_cameras.clone(),
        };
        write_keypoint_archive(&out.join(format!("{}.npz", session.name)), &archive)?;
        results.push((session.name.clone(), poses));
    }
    bar.finish_and_clear();
    let all_frames: Vec<[f64; 3]> = results
        .iter()
        .flat_map(|(_, p)| p.positions.iter().copied())
        .collect();
    let frame_count = all_frames.len() / names.len();
    let pooled = PoseSequence::new(names.clone(), (0..frame_count).collect(), all_frames)?;
    let skeleton = Skeleton::measure(&pooled, &edges, &weights)
        .context("skeleton: edge indices out of range")?;
    write_skeleton(&out.join("skeleton.toml"), &skeleton)?;
    Ok((dataset, results))
}
