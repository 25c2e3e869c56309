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
    /// A network or loss configuration whose values do not fit together, as the preset's
    /// check says.
    #[error(transparent)]
    Config(#[from] preset::ConfigError),
    /// A network input of no pixels.
    #[error("invalid model configuration: input_size must be > 0")]
    ZeroInputSize,
    /// A cube that is not finite, or of no size.
    #[error(
        "invalid model configuration: cube centre {centre:?} and side {side} must be finite, \
         side > 0"
    )]
    InvalidCube {
        /// Cube centre, world units.
        centre: [f64; 3],
        /// Cube side, world units.
        side: f64,
    },
    /// The volumes of one pass need more memory than is available: fewer frame sets per pass
    /// (a smaller batch), a smaller volume or fewer heatmap channels fit.
    #[error(
        "invalid model configuration: model.volume_side = {volume_side} with {heatmap_channels} \
         heatmap channels, {views} views and {frame_sets} frame sets per pass needs at least \
         {:.1} GiB for its volumes, and {:.1} GiB are available: lower model.volume_side, \
         model.heatmap_channels or train.batch_size",
        needed / GIB,
        available / GIB
    )]
    VolumesTooLarge {
        /// `model.volume_side`.
        volume_side: usize,
        /// `model.heatmap_channels`.
        heatmap_channels: usize,
        /// Views per frame set.
        views: usize,
        /// Frame sets per pass.
        frame_sets: usize,
        /// Bytes the volumes need.
        needed: f64,
        /// Bytes available.
        available: f64,
    },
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
    /// Frames of another shape than the network and its cameras take.
    #[error(
        "input tensors: frames have shape {shape:?}, expected [N, {views}, 3, {size}, {size}]"
    )]
    FrameShape {
        /// The frames' shape.
        shape: Vec<i64>,
        /// Views of the cameras.
        views: usize,
        /// The network's input size.
        size: i64,
    },
    /// The triangulation lifting given fewer than two views.
    #[error(
        "input tensors: {views} view(s), and lifting = \"triangulation\" needs at least 2 to \
         triangulate from (train on 2 or more cameras, or use the volume lifting)"
    )]
    TooFewViews {
        /// Views of the cameras.
        views: usize,
    },
    /// Cameras of another number of samples than the batch (1 or one per frame set).
    #[error("input tensors: {samples} camera samples for a batch of {batch} frame sets")]
    CameraSamples {
        /// Samples of the cameras.
        samples: usize,
        /// Frame sets of the batch.
        batch: usize,
    },
    /// Cameras to join into one batch that differ in views, image size or cube side.
    #[error(
        "input tensors: cameras of {} views at {:?} px with a {} cube cannot join cameras of {} \
         views at {:?} px with a {} cube",
        other.0, other.1, other.2, first.0, first.1, first.2
    )]
    CamerasDiffer {
        /// The first part's views, image size and cube side.
        first: (usize, [u32; 2], f64),
        /// Those of the part that differs.
        other: (usize, [u32; 2], f64),
    },
    /// No cameras to join.
    #[error("input tensors: no cameras to concatenate")]
    NoCameras,
    /// Subject-centred volumes on a dataset whose scene has no subject side.
    #[error(
        "{}: the scene has no subject side: run `bkind3d locate --data {}` (model.cube = \
         \"subject\" centres the cube on the subject's track) or give --subject-side",
        dataset.display(),
        dataset.display()
    )]
    NoSubjectSide {
        /// The dataset folder.
        dataset: std::path::PathBuf,
    },
    /// Subject-centred volumes on a session without a subject track.
    #[error(
        "session {session} has no subject track: run `bkind3d locate --data {}` first \
         (model.cube = \"subject\" centres the cube on it)",
        dataset.display()
    )]
    NoTrack {
        /// The session.
        session: String,
        /// The dataset folder.
        dataset: std::path::PathBuf,
    },
    /// A frame past the end of a session's subject track.
    #[error("session {session}: the track has no frame {frame}")]
    NoTrackFrame {
        /// The session.
        session: String,
        /// The frame.
        frame: usize,
    },
}

/// Bytes in a GiB, for messages.
const GIB: f64 = (1u64 << 30) as f64;
