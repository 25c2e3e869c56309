//! Where each file of a run folder is, its one description, and the `checkpoints/latest`
//! marker that names the checkpoint to resume from.

use std::path::{Path, PathBuf};

/// File in `checkpoints/` holding the name of the latest checkpoint's sidecar.
pub const LATEST: &str = "latest";

/// Paths inside a run folder.
#[derive(Clone, Debug)]
pub struct RunPaths {
    /// The run folder.
    pub root: PathBuf,
    /// `config.toml`: the resolved preset and the dataset ([`crate::RunConfig`]).
    pub config: PathBuf,
    /// `metrics.jsonl`: one record per optimizer step.
    pub metrics: PathBuf,
    /// `checkpoints/`: `step-XXXXXX.{safetensors,json}` and the `latest` marker.
    pub checkpoints: PathBuf,
    /// `bkind3d predict`'s default output folder.
    pub predictions: PathBuf,
    /// `bkind3d report`'s default output folder.
    pub report: PathBuf,
    /// `calibration-refined.toml`: the rig with the cameras training refined
    /// (`train.cameras.refine`), an anipose calibration.
    pub refined_calibration: PathBuf,
    /// `cameras-refined.json`: how far training moved each camera.
    pub camera_changes: PathBuf,
}

impl RunPaths {
    /// The paths of the run at `root`.
    pub fn new(root: &Path) -> RunPaths {
        RunPaths {
            root: root.to_path_buf(),
            config: root.join("config.toml"),
            metrics: root.join("metrics.jsonl"),
            checkpoints: root.join("checkpoints"),
            predictions: root.join("predictions"),
            report: root.join("report"),
            refined_calibration: root.join("calibration-refined.toml"),
            camera_changes: root.join("cameras-refined.json"),
        }
    }

    /// File stem of the checkpoint after `step` steps.
    pub fn step_stem(step: u64) -> String {
        format!("step-{step:06}")
    }

    /// Sidecar of the final weights.
    pub fn final_sidecar(&self) -> PathBuf {
        self.root.join("final.json")
    }

    /// The steps of the checkpoints in `checkpoints/` (`step-XXXXXX.json`), in order.
    pub fn checkpoint_steps(&self) -> Vec<u64> {
        let mut steps: Vec<u64> = std::fs::read_dir(&self.checkpoints)
            .into_iter()
            .flatten()
            .filter_map(|entry| {
                let name = entry.ok()?.file_name().into_string().ok()?;
                name.strip_prefix("step-")?
                    .strip_suffix(".json")?
                    .parse()
                    .ok()
            })
            .collect();
        steps.sort_unstable();
        steps
    }

    /// The sidecar of the checkpoint of `step`.
    pub fn checkpoint_sidecar(&self, step: u64) -> PathBuf {
        self.checkpoints
            .join(format!("{}.json", Self::step_stem(step)))
    }

    /// The weights to predict with: `final.json` when training finished, otherwise the
    /// latest checkpoint.
    pub fn best_sidecar(&self) -> PathBuf {
        let final_sidecar = self.final_sidecar();
        if final_sidecar.exists() {
            return final_sidecar;
        }
        latest_sidecar(&self.checkpoints).unwrap_or(final_sidecar)
    }
}

/// The checkpoint sidecar that the marker `checkpoints/latest` names (an error when there is no
/// marker to read).
pub fn latest_sidecar(checkpoints: &Path) -> std::io::Result<PathBuf> {
    let name = std::fs::read_to_string(checkpoints.join(LATEST))?;
    Ok(checkpoints.join(name.trim()))
}

/// Makes the marker `checkpoints/latest` name `sidecar` (written atomically).
pub fn mark_latest(checkpoints: &Path, sidecar: &Path) -> Result<(), files::WriteError> {
    let name = sidecar
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    files::write_atomic(&checkpoints.join(LATEST), format!("{name}\n").as_bytes())
}
