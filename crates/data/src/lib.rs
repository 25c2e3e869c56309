//! Datasets for bkind3d: the readers of the layouts users have (synthetic, anipose, Rat7M,
//! Human3.6M) into one in-memory [`Dataset`], video decoding and encoding through ffmpeg, and
//! the synthetic multi-view behavioural benchmark (skeletons, motion, arena, cameras, CPU
//! renderer, Anipose-like project).
//!
//! - [`Dataset::open`] / [`Dataset::open_with`]: any layout ([`detect`]ed or forced with
//!   [`OpenOptions`]) read into sessions of synchronized frames with their cameras, ground
//!   truth, [`Split`] and [`Scene`]; the calibration's unit of length is checked against the
//!   scene's on the way (a calibration in metres against a scene in millimetres is an error);
//! - [`generate`] / [`synth::Generator`]: the synthetic benchmark, written whole or not at all;
//! - [`video`]: ffmpeg decoding (with a frame cache) and encoding;
//! - [`info::inspect`]: what a folder holds and every problem found while reading it.
//!
//! A tiny synthetic dataset, generated into a temporary folder and opened again:
//!
//! ```
//! use data::{Dataset, Layout, SynthConfig};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let root = dir.path().join("rodent");
//! let config = SynthConfig {
//!     sessions: 2,
//!     test_sessions: Some(1),
//!     frames: Some(3),
//!     cameras: 2,
//!     size: [32, 32],
//!     ..SynthConfig::default()
//! };
//! data::generate(&config, &root, false, &|_done, _total| {}).unwrap();
//!
//! let dataset = Dataset::open(&root).unwrap();
//! assert_eq!(dataset.layout, Layout::Synthetic);
//! assert_eq!(dataset.rig.names(), ["cam_1", "cam_2"]);
//! assert_eq!(dataset.session_names(&dataset.train_indices()), ["s01-d1"]);
//! assert_eq!(dataset.session_names(&dataset.test_indices()), ["s02-d1"]);
//! let frames = dataset.sessions[0].load_frame_set(2).unwrap();
//! assert_eq!((frames.len(), frames[0].dimensions()), (2, (32, 32)));
//! ```

#![warn(missing_docs)]

pub mod arena;
pub mod contact_sheet;
pub mod cube;
pub mod dataset;
pub mod error;
mod frame_source;
pub mod info;
pub mod kinematics;
pub mod locate;
pub mod motion;
pub mod options;
pub mod picture;
pub mod project;
mod readers;
pub mod render;
pub mod rig_builder;
pub mod rng;
pub mod skeleton;
pub mod subject;
pub mod synth;
pub mod video;
pub mod window;

pub use dataset::{Dataset, Scene, Session};
pub use error::DataError;
pub use options::{Layout, OpenOptions};
pub use project::Split;
pub use readers::detect;
pub use synth::{generate, SynthConfig, SynthSummary};
