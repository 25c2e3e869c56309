//! `manifest.toml`: which run, weights, dataset, cameras and sessions made a predictions folder,
//! and in which formats; `evaluate`, `report` and `label` check it.

use crate::{Format, PredictionsError, MANIFEST};
use serde::{Deserialize, Serialize};
use smooth::Smoothing;
use std::path::{Path, PathBuf};

fn default_formats() -> Vec<Format> {
    Format::DEFAULT.to_vec()
}

/// What made a predictions folder (`manifest.toml`); `evaluate` and `report` check it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The run folder whose weights predicted.
    pub run: PathBuf,
    /// The weights' sidecar file.
    pub weights: PathBuf,
    /// Training steps of those weights.
    pub step: u64,
    /// The dataset predicted.
    pub data: PathBuf,
    /// Cameras the keypoints were inferred from, in rig order.
    pub cameras: Vec<String>,
    /// Sessions predicted (one file of each of [`Manifest::formats`] each).
    pub sessions: Vec<String>,
    /// Keypoints per frame.
    pub keypoints: usize,
    /// The per-session files written (manifests written before formats were chosen: the
    /// anipose CSV and the npz).
    #[serde(default = "default_formats")]
    pub formats: Vec<Format>,
    /// How the tracks were smoothed over time (absent: none, as manifests written before
    /// smoothing; written only when there was some, so theirs read and write back alike).
    #[serde(default, skip_serializing_if = "Smoothing::is_none")]
    pub smoothing: Smoothing,
}

impl Manifest {
    /// The dataset the predictions in `folder` were made on, as its manifest says (`None`
    /// without a readable one): the dataset to read them with, unless told another.
    pub fn dataset_of(folder: &Path) -> Option<PathBuf> {
        Manifest::read(folder).ok().map(|m| m.data)
    }

    /// Reads `manifest.toml` of the predictions folder `folder`.
    pub fn read(folder: &Path) -> Result<Manifest, PredictionsError> {
        let path = folder.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|source| PredictionsError::Io {
            path: path.clone(),
            source,
        })?;
        toml::from_str(&text).map_err(|source| PredictionsError::Manifest { path, source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifests_without_formats_read_as_the_default_ones() {
        let dir = tempfile::tempdir().unwrap();
        let old = "run = \"r\"\nweights = \"r/final.json\"\nstep = 3\ndata = \"d\"\n\
                   cameras = [\"cam_1\"]\nsessions = [\"s01\"]\nkeypoints = 4\n";
        std::fs::write(dir.path().join(MANIFEST), old).unwrap();
        let manifest = Manifest::read(dir.path()).unwrap();
        assert_eq!(manifest.formats, Format::DEFAULT);
        assert_eq!(manifest.smoothing, Smoothing::None);
        let text = toml::to_string_pretty(&Manifest {
            formats: vec![Format::Npz, Format::Dlc3d],
            ..manifest
        })
        .unwrap();
        assert!(
            text.contains("\"npz\"") && text.contains("\"dlc3d\""),
            "{text}"
        );
    }
}
