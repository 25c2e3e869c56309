//! The BKinD-3D networks, differentiable multi-view geometry and losses (libtorch via tch):
//! encoder -> heatmaps -> unprojection -> view aggregation -> V2V -> soft-argmax -> 3D
//! keypoints -> projection -> edge maps -> reconstruction decoder, and the training losses.

pub mod batch;
pub mod bench;
pub mod cameras;
pub mod checkpoint;
pub mod config;
pub mod decoder;
pub mod edges;
pub mod encoder;
pub mod flops;
pub mod head;
pub mod losses;
pub mod net;
pub mod perceptual;
pub mod predict;
pub mod preset;
pub mod process;
pub mod project;
pub mod softargmax;
pub mod ssim;
pub mod train;
pub mod unproject;
pub mod v2v;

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
