//! The predictions folder of bkind3d, without torch: written by `predict` ([`PredictionsWriter`])
//! and read by `evaluate`, `report` and `label` ([`read_session`], [`read_poses`]). Per session
//! an anipose pose-3d CSV and a NumPy archive (the default [`Format`]s), optionally an NWB file
//! (ndx-pose) and a DeepLabCut-3D CSV; the discovered `skeleton.toml`, and a `manifest.toml`
//! ([`Manifest`]) saying which run, weights, cameras, sessions and formats made them.
//!
//! ```text
//! <out>/
//!   <session>.csv         anipose pose-3d CSV (anipose's filter-3d and label commands, and
//!                         keypoint-MoSeq's "anipose" loader, read it)
//!   <session>.npz         keypoints, frames, names, every learned edge and weight, cameras,
//!                         confidence
//!   <session>.nwb         NWB 2 with ndx-pose (keypoint-MoSeq's "nwb" loader, movement and
//!                         DANDI read it); its Skeleton is the learned weights' spanning tree
//!   skeleton.toml         every learned edge: weight and mean length
//!   manifest.toml
//! <out>-dlc3d/
//!   <session>.csv         DeepLabCut-3D CSV (header rows scorer / bodyparts / coords)
//! ```
//!
//! The DeepLabCut-3D CSVs are beside the folder, not in it, because keypoint-MoSeq's anipose
//! loader reads every `.csv` below the folder it is given (by default recursively) and fails
//! on them. Folders written before kept them in `<out>/dlc3d/`; nothing of bkind3d reads them.
//!
//! In the pose-3d CSV, `score` is the peak voxel probability of the keypoint's 3D heatmap,
//! `ncams` the number of cameras fused and `error` 0 (NaN where the keypoint is unknown): see
//! [`anipose`] for why. The NWB files take what only the user knows (species, sex and age of
//! the subjects, experimenters, session starts) from `metadata.toml` in the dataset's folder
//! and `predict`'s options ([`metadata`]).
//!
//! ```
//! use predictions::{Format, READ_EXTENSIONS};
//! use std::path::Path;
//! // What `predict` writes by default is what the readers look for, the archive first.
//! assert_eq!(Format::DEFAULT, [Format::Anipose, Format::Npz]);
//! assert_eq!(READ_EXTENSIONS, ["npz", "csv"]);
//! assert_eq!("nwb".parse::<Format>(), Ok(Format::Nwb));
//! assert_eq!(
//!     Format::Dlc3d.path(Path::new("run/predictions"), "s01"),
//!     Path::new("run/predictions-dlc3d/s01.csv")
//! );
//! ```

#![warn(missing_docs)]

pub mod anipose;
pub mod error;
mod estimate;
pub mod format;
pub mod manifest;
pub mod metadata;
pub mod nwb;
pub mod read;
pub mod spec;
pub mod tree;
pub mod write;

pub use error::PredictionsError;
pub use format::Format;
pub use manifest::Manifest;
pub use metadata::{Metadata, SubjectDetails};
pub use read::{read_poses, read_session, SessionKeypoints, READ_EXTENSIONS};
pub use smooth::{self, SmoothError, Smoothing};
pub use spec::FolderSpec;
pub use write::{PredictionsWriter, SessionInput, SessionPrediction};

/// The command whose marker a predictions folder carries.
pub const PREDICT: &str = "predict";
/// File name of the manifest inside a predictions folder.
pub const MANIFEST: &str = "manifest.toml";
/// File name of the discovered skeleton inside a predictions folder.
pub const SKELETON: &str = "skeleton.toml";
/// The `scorer` of the DeepLabCut-3D CSVs and of the NWB PoseEstimation.
pub const SCORER: &str = "bkind3d";
