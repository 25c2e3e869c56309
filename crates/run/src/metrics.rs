//! The metrics log of a run: one JSON object per optimizer step in `metrics.jsonl`.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What one step measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// 1-based: the number of optimizer steps completed after this one.
    pub step: u64,
    /// Epochs completed at the start of the step (fractional).
    pub epoch: f64,
    /// The minimized loss (`model::loss::LossTerms::total`).
    pub total: f64,
    /// Reconstruction loss: perceptual + pixel.
    pub recon: f64,
    /// Perceptual (VGG16 feature) reconstruction term.
    pub perceptual: f64,
    /// Pixel reconstruction term.
    pub pixel: f64,
    /// Separation loss (logged also while the constraints are off).
    pub separation: f64,
    /// Edge-length loss (logged also while the constraints are off).
    pub length: f64,
    /// Silhouette loss, unweighted (0 when off, and in logs written before it existed).
    #[serde(default)]
    pub silhouette: f64,
    /// Forward-motion loss, unweighted (0 in logs written before it existed).
    #[serde(default)]
    pub forward: f64,
    /// Reconstruction from the reprojected keypoints (the triangulation lifting; 0 otherwise,
    /// and in logs written before it existed).
    #[serde(default)]
    pub projected_recon: f64,
    /// Reprojection error of the detections (the triangulation lifting; 0 otherwise, and in
    /// logs written before it existed).
    #[serde(default)]
    pub reprojection: f64,
    /// Multi-view consistency of the views' 3D keypoints (the depth lifting; 0 otherwise, and
    /// in logs written before it existed).
    #[serde(default)]
    pub consistency: f64,
    /// Joint gradient norm before clipping.
    pub grad_norm: f64,
    /// Seconds of the step spent reading its frames from the frame store (0 in logs written
    /// before this was measured).
    #[serde(default)]
    pub data_seconds: f64,
    /// Whether the separation and length losses were on.
    pub constraints: bool,
    /// Edges whose raw weight is > 0 after the step.
    pub active_edges: usize,
    /// Wall-clock seconds of the step (data, forward, backward, update).
    pub seconds: f64,
}

/// Appends step records to `metrics.jsonl`, flushing each line.
pub struct MetricsLog {
    path: PathBuf,
    file: std::fs::File,
}

impl MetricsLog {
    /// Opens `path` for appending, first dropping records of steps after `keep_up_to`
    /// (a resumed run re-does the steps after its checkpoint).
    pub fn open(path: &Path, keep_up_to: u64) -> std::io::Result<MetricsLog> {
        if path.exists() {
            let kept: String = read(path)?
                .into_iter()
                .filter(|m| m.step <= keep_up_to)
                .map(|m| serde_json::to_string(&m).map(|line| line + "\n"))
                .collect::<Result<_, _>>()?;
            files::write_atomic(path, kept.as_bytes()).map_err(|e| e.source)?;
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?;
        Ok(MetricsLog {
            path: path.to_path_buf(),
            file,
        })
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one record.
    pub fn append(&mut self, metrics: &StepMetrics) -> std::io::Result<()> {
        let line = serde_json::to_string(metrics)?;
        writeln!(self.file, "{line}")?;
        self.file.flush()
    }
}

/// Reads every record of a metrics log (a torn last line, from a killed run, is skipped).
pub fn read(path: &Path) -> std::io::Result<Vec<StepMetrics>> {
    let text = std::fs::read_to_string(path)?;
    Ok(text
        .lines()
        .filter_map(|line| serde_json::from_str(line).ok())
        .collect())
}
