//! The BKinD-3D model on libtorch (through tch): the network, its differentiable multi-view
//! geometry, the losses, training with exact resume, inference over whole recordings, and the
//! speed benchmark.
//!
//! The data path, one way:
//! frames -> [`network`] encoder and geometry head (heatmaps) -> [`volume`] unprojection into
//! the cube, softmax over views -> V2V -> 3D soft-argmax (keypoints) -> projection -> edge maps
//! -> reconstruction decoder -> [`loss`] (perceptual + pixel, separation, length) -> [`train`].
//! [`predict`] runs the first half on every frame of a session and hands the keypoints to the
//! predictions folder's writer (the `predictions` crate).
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
//! // Before anything is allocated: the memory a preset's volumes need for 4 frame sets of
//! // 4 views (16^3 voxels x (4 views x 8 + 8 + 4 x 8 channels) x 4 bytes each).
//! let preset = preset::Preset::resolve("cpu-small", None, &[]).unwrap();
//! let bytes = model::network::memory::volume_bytes(&preset.model, 4, 4);
//! assert_eq!(bytes, 4.0 * 4.0 * 4096.0 * 72.0);
//! ```

#![warn(missing_docs)]

pub mod bench;
pub mod checkpoint;
pub mod flops;
pub mod frames;
pub mod loss;
pub mod network;
pub mod predict;
pub mod process;
pub mod tracked_cube;
pub mod train;
pub mod vgg16;
pub mod volume;

pub use network::Bkind3d;
pub use predict::dataset::{predict_run, write_predictions_as, PredictRun, Predicted};
pub use predict::{PredictError, Predictor};
pub use train::{RunEnd, TrainError, Trainer};

/// Why the model cannot run on the given configuration, cameras or weights.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A configuration value the network cannot be built or run with (sizes that do not fit
    /// together, a cube that is not finite, volumes larger than the available memory).
    #[error("invalid model configuration: {0}")]
    Config(String),
    /// A camera the volumetric model cannot use although it is a valid camera (a fisheye
    /// lens), or a rig with no camera at all.
    #[error("camera '{camera}': {problem}")]
    Camera {
        /// The camera's name (`(none)` for an empty rig).
        camera: String,
        /// What the model cannot use about it.
        problem: String,
    },
    /// A camera that `geometry::Camera::validate`, the project's one camera check, refuses
    /// (the error names the camera and the field).
    #[error(transparent)]
    InvalidCamera(#[from] geometry::GeometryError),
    /// A rig whose cameras do not have unique names.
    #[error("invalid model configuration: {0}")]
    DuplicateCamera(#[from] geometry::DuplicateCamera),
    /// No camera images any point of a coarse grid over the cube of the volume.
    #[error("the cube (centre {centre:?}, side {side}) is seen by no camera: {detail}")]
    CubeNotVisible {
        /// Cube centre, world units.
        centre: [f64; 3],
        /// Cube side, world units.
        side: f64,
        /// How visibility was tested.
        detail: String,
    },
    /// The embedded VGG16 weights of the perceptual loss could not be read.
    #[error("VGG16 weights {path}: {problem}")]
    Weights {
        /// Where the weights came from (the path they were embedded from).
        path: String,
        /// What is wrong with them.
        problem: String,
    },
    /// Tensors (frames, cameras) of shapes or sample counts that do not go together.
    #[error("input tensors: {0}")]
    Input(String),
}

impl From<preset::ConfigError> for ModelError {
    /// A network or loss configuration that does not fit together, as the preset's check says.
    fn from(error: preset::ConfigError) -> Self {
        ModelError::Config(error.0)
    }
}
