//! Datasets for bkind3d: the synthetic multi-view behavioural benchmark (skeletons, motion,
//! scene, cameras, CPU renderer, Anipose-like layout) and the loader for that layout.

pub mod contact_sheet;
pub mod dataset;
pub mod error;
pub mod ground_truth;
pub mod layout;
pub mod motion;
pub mod pose;
mod readme;
pub mod render;
pub mod rig_builder;
pub mod rng;
pub mod scene;
pub mod skeleton;
pub mod subject;
pub mod synth;
pub mod video;

pub use dataset::{Dataset, Scene, Session};
pub use error::DataError;
pub use ground_truth::GroundTruth;
pub use layout::Split;
pub use synth::{generate, SynthConfig, SynthSummary};
