//! Datasets for bkind3d: the readers of the layouts users have (synthetic, anipose, Rat7M,
//! Human3.6M) into one in-memory [`Dataset`], the on-disk project they share (file names,
//! `config.toml`, `split.toml`, the subject tracks), and video decoding and encoding through
//! ffmpeg. The synthetic benchmark that writes the synthetic layout is the `synth` crate; the
//! label-free localiser that writes the subject tracks is the `locate` crate.
//!
//! - [`Dataset::open`] / [`Dataset::open_with`]: any layout ([`detect`]ed or forced with
//!   [`OpenOptions`]) read into sessions of synchronized frames with their cameras, ground
//!   truth, [`Split`] and [`Scene`]; the calibration's unit of length is checked against the
//!   scene's on the way (a calibration in metres against a scene in millimetres is an error);
//! - [`track::SubjectTrack`]: a session's subject track, as the localiser writes it;
//! - [`video`]: ffmpeg decoding (with a frame cache) and encoding;
//! - [`info::inspect`]: what a folder holds and every problem found while reading it.
//!
//! A tiny synthetic dataset (written by the `synth` crate) opened:
//!
//! ```
//! use data::{Dataset, Layout};
//! use synth::SynthConfig;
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
//! synth::generate(&config, &root, false, &|_done, _total| {}).unwrap();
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

mod camera_subset;
pub mod cube;
pub mod dataset;
pub mod error;
mod frame_source;
pub mod image_file;
pub mod info;
pub mod options;
pub mod picture;
pub mod project;
mod readers;
pub mod resample;
pub mod rng;
pub mod track;
pub mod truth;
pub mod video;
pub mod window;

pub use dataset::{Dataset, Scene, Session};
pub use error::DataError;
pub use options::{Layout, OpenOptions};
pub use project::Split;
pub use readers::detect;
