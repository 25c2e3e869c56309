//! The synthetic multi-view behavioural benchmark of bkind3d: articulated skeletons
//! ([`skeleton`]) and the individuals drawn from them ([`subject`]), their motion
//! ([`motion`]) in an arena ([`arena`]) filmed by a ring of cameras ([`rig_builder`]), a CPU
//! renderer ([`render`]), and the writer of a whole dataset in the synthetic layout that
//! `data::Dataset::open` reads ([`Generator`], [`generate`]): frames and/or videos, exact
//! calibration, ground truth, split, a README and a contact sheet, written whole or not at all.
//! Output is byte-for-byte reproducible from the [`SynthConfig`] and its seed.
//!
//! A generator for a tiny benchmark: one frame rendered in memory, then the whole dataset
//! written and opened again as the synthetic layout:
//!
//! ```
//! use synth::{Generator, SynthConfig};
//!
//! let config = SynthConfig {
//!     sessions: 2,
//!     frames: Some(3),
//!     cameras: 2,
//!     size: [32, 24],
//!     ..SynthConfig::default()
//! };
//! let generator = Generator::new(&config).unwrap();
//! let recording = generator.recording(0);
//! let views = generator.render_frame(&recording, 0);
//! assert_eq!((views.len(), views[0].dimensions()), (2, (32, 24)));
//!
//! let dir = tempfile::tempdir().unwrap();
//! let summary = generator.write(&dir.path().join("rodent"), false, &|_, _| {}).unwrap();
//! assert_eq!((summary.joints, summary.frames_per_session), (generator.skeleton.len(), 3));
//! let dataset = data::Dataset::open(&summary.root).unwrap();
//! assert_eq!(dataset.layout, data::Layout::Synthetic);
//! assert_eq!(dataset.sessions.len(), 2);
//! ```

#![warn(missing_docs)]

pub mod arena;
pub mod contact_sheet;
pub mod generator;
pub mod kinematics;
pub mod motion;
pub mod realism;
pub mod render;
pub mod rig_builder;
pub mod skeleton;
pub mod subject;

pub use generator::{
    estimate, generate, Generator, Realism, Recording, SynthConfig, SynthEstimate, SynthSummary,
};
