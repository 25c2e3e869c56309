//! Datasets for bkind3d: the synthetic multi-view behavioural benchmark (skeletons, motion,
//! scene, cameras, CPU renderer, Anipose-like layout), video decoding, and the readers of the
//! layouts users have (synthetic, anipose, Rat7M) into one in-memory dataset type.

pub mod contact_sheet;
pub mod dataset;
pub mod error;
mod frame_source;
pub mod ground_truth;
pub mod info;
pub mod layout;
pub mod motion;
pub mod pose;
mod readers;
mod readme;
pub mod render;
pub mod rig_builder;
pub mod rng;
pub mod scene;
pub mod skeleton;
pub mod subject;
pub mod synth;
pub mod video;

pub use dataset::{Dataset, OpenOptions, Scene, Session};
pub use error::DataError;
pub use ground_truth::GroundTruth;
pub use layout::Split;
pub use readers::{detect, Layout};
pub use synth::{generate, SynthConfig, SynthSummary};
