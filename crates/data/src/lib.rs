//! Datasets for bkind3d: the readers of the layouts users have (synthetic, anipose, Rat7M,
//! Human3.6M) into one in-memory [`Dataset`], video decoding and encoding through ffmpeg, and
//! the synthetic multi-view behavioural benchmark (skeletons, motion, arena, cameras, CPU
//! renderer, Anipose-like project).

pub mod arena;
pub mod contact_sheet;
pub mod dataset;
pub mod error;
mod frame_source;
pub mod info;
pub mod kinematics;
pub mod motion;
pub mod options;
pub mod project;
mod readers;
mod readme;
pub mod render;
pub mod rig_builder;
pub mod rng;
pub mod skeleton;
pub mod subject;
pub mod synth;
pub mod video;

pub use dataset::{Dataset, Scene, Session};
pub use error::DataError;
pub use options::{Layout, OpenOptions};
pub use project::Split;
pub use readers::detect;
pub use synth::{generate, SynthConfig, SynthSummary};
