//! The layout of a run folder, its one description: `config.toml` (resolved preset + dataset
//! path), `metrics.jsonl`, `checkpoints/step-XXXXXX.{safetensors,json}` +
//! `checkpoints/latest`, `final.{safetensors,json}`, and what later commands add:
//! `predictions/` and `report/`.

use data::{OpenOptions, Scene};
use preset::{Preset, PresetError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `config.toml` holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The dataset the run was trained on.
    pub data: PathBuf,
    /// How that dataset was opened (layout, frame steps, ...).
    #[serde(default)]
    pub data_options: OpenOptions,
    /// The scene the run trained in: the cube (centre, side), units, frame rate and frame
    /// gap. Prediction uses it (not the scene a dataset derives when reopened); absent in runs
    /// made before bkind3d kept it.
    #[serde(default)]
    pub scene: Option<Scene>,
    /// The resolved preset.
    pub preset: Preset,
}

impl RunConfig {
    /// Reads `config.toml` of the run at `root`.
    pub fn read(root: &Path) -> Result<RunConfig, PresetError> {
        let path = RunPaths::new(root).config;
        let text = std::fs::read_to_string(&path).map_err(|source| PresetError::Read {
            path: path.clone(),
            source,
        })?;
        toml::from_str(&text).map_err(|source| PresetError::Toml {
            origin: path.display().to_string(),
            source,
        })
    }

    /// The TOML text of `config.toml`.
    pub fn to_toml(&self) -> Result<String, PresetError> {
        toml::to_string_pretty(self).map_err(PresetError::Serialize)
    }
}

/// Paths inside a run folder.
#[derive(Clone, Debug)]
pub struct RunPaths {
    /// The run folder.
    pub root: PathBuf,
    /// `config.toml`: the resolved preset and the dataset ([`RunConfig`]).
    pub config: PathBuf,
    /// `metrics.jsonl`: one record per optimizer step.
    pub metrics: PathBuf,
    /// `checkpoints/`: `step-XXXXXX.{safetensors,json}` and the `latest` marker.
    pub checkpoints: PathBuf,
    /// `bkind3d predict`'s default output folder.
    pub predictions: PathBuf,
    /// `bkind3d report`'s default output folder.
    pub report: PathBuf,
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

    /// The weights to predict with: `final.json` when training finished, otherwise the
    /// latest checkpoint.
    pub fn best_sidecar(&self) -> PathBuf {
        let final_sidecar = self.final_sidecar();
        if final_sidecar.exists() {
            return final_sidecar;
        }
        crate::checkpoint::latest(&self.checkpoints).unwrap_or(final_sidecar)
    }
}
