//! The predictions folder of bkind3d, without torch: written by `predict` ([`PredictionsWriter`])
//! and read by `evaluate`, `report` and `label` ([`read_session`], [`read_poses`]). Per session
//! an anipose pose-3d CSV and a NumPy archive (the default [`Format`]s), optionally an NWB file
//! (ndx-pose) and a DeepLabCut-3D CSV; the discovered `skeleton.toml`, and a `manifest.toml`
//! ([`Manifest`]) saying which run, weights, cameras, sessions and formats made them.
//!
//! ```text
//! <session>.csv         anipose pose-3d CSV (keypoint-MoSeq's "anipose" loader reads it)
//! <session>.npz         keypoints, frames, names, skeleton, cameras, confidence
//! <session>.nwb         NWB 2 with ndx-pose (keypoint-MoSeq's "nwb" loader reads it)
//! dlc3d/<session>.csv   DeepLabCut-3D CSV (header rows scorer / bodyparts / coords)
//! skeleton.toml         the learned skeleton
//! manifest.toml
//! ```
//!
//! The DeepLabCut-3D CSVs are in their own folder because keypoint-MoSeq's anipose loader
//! reads every `.csv` below the folder it is given.
//!
//! In the pose-3d CSV, `score` is the peak voxel probability of the keypoint's 3D heatmap and
//! `ncams` the number of cameras used; `error` is NaN, because a keypoint comes from the fused
//! 3D volume, with no per-view 2D detection to measure a reprojection error against.
//!
//! ```
//! use predictions::{Format, READ_EXTENSIONS};
//! // What `predict` writes by default is what the readers look for, the archive first.
//! assert_eq!(Format::DEFAULT, [Format::Anipose, Format::Npz]);
//! assert_eq!(READ_EXTENSIONS, ["npz", "csv"]);
//! assert_eq!("nwb".parse::<Format>(), Ok(Format::Nwb));
//! assert_eq!(Format::Dlc3d.file("s01"), std::path::Path::new("dlc3d/s01.csv"));
//! ```

#![warn(missing_docs)]

pub mod error;
pub mod format;
pub mod manifest;
pub mod read;
pub mod write;

pub use error::PredictionsError;
pub use format::Format;
pub use manifest::Manifest;
pub use read::{read_poses, read_session, SessionKeypoints, READ_EXTENSIONS};
pub use write::{FolderSpec, PredictionsWriter, SessionInput, SessionPrediction};

/// The command whose marker a predictions folder carries.
pub const PREDICT: &str = "predict";
/// File name of the manifest inside a predictions folder.
pub const MANIFEST: &str = "manifest.toml";
/// File name of the discovered skeleton inside a predictions folder.
pub const SKELETON: &str = "skeleton.toml";
/// Folder of the DeepLabCut-3D CSVs inside a predictions folder.
pub const DLC3D_FOLDER: &str = "dlc3d";
/// The `scorer` of the DeepLabCut-3D CSVs and of the NWB PoseEstimation.
pub const SCORER: &str = "bkind3d";
