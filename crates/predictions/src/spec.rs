//! What every file of a predictions folder shares: [`FolderSpec`].

use crate::metadata::Metadata;
use crate::Format;
use geometry::Camera;
use smooth::Smoothing;
use std::path::PathBuf;

/// What every file of a predictions folder shares: the formats, which weights predicted which
/// data from which cameras, and the learned skeleton.
#[derive(Clone, Debug)]
pub struct FolderSpec {
    /// The per-session files (at least one; repeats ignored).
    pub formats: Vec<Format>,
    /// The run folder whose weights predicted.
    pub run: PathBuf,
    /// The weights' sidecar file.
    pub weights: PathBuf,
    /// Training steps of those weights.
    pub step: u64,
    /// The dataset predicted.
    pub data: PathBuf,
    /// The cameras the keypoints were inferred from, in rig order, as the dataset calibrates
    /// them (each `.npz` holds them, the manifest names them).
    pub cameras: Vec<Camera>,
    /// Keypoints per frame J.
    pub keypoints: usize,
    /// The learned skeleton's keypoint pairs.
    pub edges: Vec<[usize; 2]>,
    /// The weight of each of [`FolderSpec::edges`].
    pub edge_weights: Vec<f64>,
    /// Frames per second of the recording (the NWB timestamps).
    pub fps: f64,
    /// Symbol of the world length unit; `None` where the calibration's unit is not known.
    pub unit: Option<String>,
    /// What the NWB files record beyond the keypoints (people, subjects, session starts).
    pub metadata: Metadata,
    /// How each keypoint's track is smoothed over time before it is written.
    pub smoothing: Smoothing,
}
