//! A run's `config.toml`: the dataset, how it was opened, the scene the run trained in and the
//! resolved preset, written when training starts and read by every later command.

use crate::RunPaths;
use data::{OpenOptions, Scene};
use preset::Preset;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Why a run's `config.toml` could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum RunConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not TOML, or not a run configuration.
    #[error("invalid TOML in {}: {source}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// The TOML error.
        #[source]
        source: toml::de::Error,
    },
    /// The configuration could not be written as TOML.
    #[error("invalid configuration: {0}")]
    Serialize(toml::ser::Error),
}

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
    /// libtorch intra-op threads the run trained with: the count changes results (sums run
    /// in another order), so `train --resume` uses it again. Absent (not recorded) in runs
    /// made before bkind3d kept it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// The subject tracks the run trained on ([`crate::tracks::track_digests`]); absent in
    /// runs made before bkind3d kept them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracks: Option<crate::tracks::TrackDigests>,
}

/// `options` with a relative tracks folder made absolute, so that the run finds the tracks it
/// trained with from any working folder.
pub fn absolute_tracks(options: &OpenOptions) -> OpenOptions {
    let mut options = options.clone();
    if let Some(tracks) = &options.tracks {
        if let Ok(absolute) = std::path::absolute(tracks) {
            options.tracks = Some(absolute);
        }
    }
    options
}

impl RunConfig {
    /// Reads `config.toml` of the run at `root`.
    pub fn read(root: &Path) -> Result<RunConfig, RunConfigError> {
        let path = RunPaths::new(root).config;
        let text = std::fs::read_to_string(&path).map_err(|source| RunConfigError::Read {
            path: path.clone(),
            source,
        })?;
        toml::from_str(&text).map_err(|source| RunConfigError::Toml { path, source })
    }

    /// The TOML text of `config.toml`.
    pub fn to_toml(&self) -> Result<String, RunConfigError> {
        toml::to_string_pretty(self).map_err(RunConfigError::Serialize)
    }
}
