//! Evaluation of discovered 3D keypoints with the paper's protocol: regressors fitted on the
//! train sessions (least squares, ridge, MLP), MPJPE / PMPJPE / N-MPJPE on the validation and
//! test sessions beside the centroid and heading-aware baselines, per-joint tables, and the
//! lookup of per-session prediction and ground-truth files. No torch.
//!
//! ```
//! use eval::{evaluate, EvaluationOptions, PoseSequence, SessionPoses};
//! // Keypoints that are the true joints shifted by 10: the linear map undoes nothing it
//! // cannot, and the mean-shift error is exactly 0.
//! let names = vec!["a".to_string(), "b".to_string()];
//! let session = |name: &str, offset: f64| {
//!     let truth: Vec<[f64; 3]> = (0..20)
//!         .flat_map(|t| {
//!             let x = t as f64;
//!             [[x, 0.0, 1.0], [x, 1.0 + 0.1 * x, 1.0]]
//!         })
//!         .collect();
//!     let moved = truth.iter().map(|p| [p[0] + offset, p[1], p[2]]).collect();
//!     SessionPoses {
//!         name: name.into(),
//!         prediction: PoseSequence::new(names.clone(), (0..20).collect(), moved).unwrap(),
//!         truth: PoseSequence::new(names.clone(), (0..20).collect(), truth).unwrap(),
//!     }
//! };
//! let scored = evaluate(&[session("s1", 10.0)], &[session("s2", 10.0)], &EvaluationOptions::default()).unwrap();
//! assert!(scored.model().unwrap().errors.mean.mean_shift_mpjpe < 1e-6);
//! ```

#![warn(missing_docs)]

pub mod baselines;
pub mod body;
pub mod error;
pub mod evaluation;
pub mod input;
pub mod metrics;
pub mod on_body;
pub mod protocol;
pub mod regress;
pub mod session;

pub use error::EvalError;
pub use evaluation::Evaluation;
pub use metrics::{ErrorTable, Metrics};
pub use on_body::{on_body, OnBody};
pub use pose::PoseSequence;
pub use protocol::{evaluate, evaluate_with_validation, EvaluationOptions};
pub use regress::{MlpOptions, Regressor};
pub use session::SessionPoses;
