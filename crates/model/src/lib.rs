//! The BKinD-3D model on libtorch (through tch): the network, its differentiable multi-view
//! geometry, the losses, training with exact resume, inference over whole recordings, and the
//! speed benchmark.
//!
//! The data path, one way:
//! frames -> [`network`] encoder and geometry head (heatmaps) -> [`volume`] unprojection into
//! the cube, softmax over views -> V2V -> 3D soft-argmax (keypoints) -> projection -> edge maps
//! -> reconstruction decoder -> [`loss`] (perceptual + pixel, separation, length) -> [`train`].
//! [`predict`] runs the first half on every frame of a session and writes the predictions.
//!
//! Shape letters used in every tensor's doc comment:
//!
//! | letter | meaning |
//! |---|---|
//! | N | multi-view samples in a batch (frame pairs in training, frame sets in inference) |
//! | M | frame sets through the encoder at once (2 N in training: the t and t+k halves) |
//! | V | views (cameras) |
//! | C | heatmap channels of the geometry head |
//! | F | feature channels of an encoder level |
//! | H, W | network input height and width (square: the preset's `input_size`) |
//! | h, w | a feature map's or drawing's height and width (H/4 for heatmaps) |
//! | B | voxels per cube side (B^3 voxels) |
//! | J | keypoints |
//! | P | keypoint pairs, J (J - 1) / 2 |
//! | E | drawing channels per view and time (1 for edge maps, J for point blobs) |
//! | T | frames of a session |
//!
//! ```
//! // Presets are data: resolve one, with an override, and check what it says.
//! let preset = model::Preset::resolve("smoke", None, &["model.keypoints=5".into()]).unwrap();
//! assert_eq!(preset.model.keypoints, 5);
//! assert_eq!(preset.model.pairs(), 10);
//! assert!(model::preset_names().contains(&"paper"));
//! ```

pub mod bench;
pub mod checkpoint;
pub mod frames;
pub mod loss;
pub mod network;
pub mod predict;
pub mod predictions;
pub mod preset;
pub mod train;
pub mod volume;

pub use network::Bkind3d;
pub use predict::{PredictError, Predictor};
pub use predictions::{
    predict_run, write_predictions, Manifest, PredictRun, Predicted, SessionPrediction,
};
pub use preset::{preset_names, Preset, PresetError};
pub use train::run_dir::{RunConfig, RunPaths};
pub use train::{RunEnd, TrainError, Trainer};

/// Why the model cannot run on the given configuration, cameras or weights.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("invalid model configuration: {0}")]
    Config(String),
    #[error("camera '{camera}': {problem}")]
    Camera { camera: String, problem: String },
    #[error("the cube (centre {centre:?}, side {side}) is seen by no camera: {detail}")]
    CubeNotVisible {
        centre: [f64; 3],
        side: f64,
        detail: String,
    },
    #[error("VGG16 weights {path}: {problem}")]
    Weights { path: String, problem: String },
    #[error("input tensors: {0}")]
    Input(String),
}
