//! Evaluation of discovered 3D keypoints with the paper's protocol: regressors fitted on the
//! train sessions (least squares, ridge, MLP), MPJPE / PMPJPE / N-MPJPE on the test sessions,
//! per-joint tables, and the keypoint file formats (pose CSV, anipose pose-3d CSV, NumPy .npz,
//! skeleton.toml). No torch.

pub mod body;
pub mod error;
pub mod formats;
pub mod input;
pub mod metrics;
pub mod pose;
pub mod protocol;
pub mod regress;
pub mod report;
pub mod report_page;

pub use error::EvalError;
pub use metrics::{ErrorTable, Metrics};
pub use pose::PoseSequence;
pub use protocol::{evaluate, EvaluationOptions, Session};
pub use regress::{MlpOptions, Regressor};
pub use report::Report;
