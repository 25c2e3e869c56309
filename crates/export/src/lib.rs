//! Writers for the files users hand bkind3d's 3D keypoints to, each checked once against the
//! reading software (pynwb / ndx-pose, pandas, keypoint-MoSeq; `tools/check_exports*.py`)
//! and pinned by committed fixtures:
//!
//! - [`nwb::write_nwb`]: an NWB 2.x file holding the keypoints as an ndx-pose
//!   `PoseEstimation` (one `PoseEstimationSeries` per keypoint, a `Skeleton`, the calibrated
//!   cameras, the subject), with the namespace specifications embedded so that readers
//!   without ndx-pose installed open it too;
//! - [`dlc::write_dlc3d_csv`]: DeepLabCut's 3D CSV (header rows scorer / bodyparts / coords,
//!   an index column of frame numbers), as `DataFrame.to_csv` writes DeepLabCut's `df_3d`.
//!
//! The anipose pose-3d CSV that keypoint-MoSeq also reads is written by
//! [`pose::write_pose3d_csv`]; this crate's tests pin that keypoint-MoSeq loads it.
//!
//! Every file is written to a temporary beside its final path and renamed into place: a
//! failed write leaves nothing under the final name.
//!
//! ```
//! use pose::PoseSequence;
//! let poses = PoseSequence::new(
//!     PoseSequence::keypoint_names(2),
//!     vec![0, 1],
//!     vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [1.0, 2.0, 3.0], [11.0, 2.0, 3.0]],
//! )
//! .unwrap();
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("s01.csv");
//! export::write_dlc3d_csv(&path, &poses, "bkind3d").unwrap();
//! let text = std::fs::read_to_string(&path).unwrap();
//! assert!(text.starts_with("scorer,bkind3d,bkind3d"));
//! assert_eq!(text.lines().count(), 3 + 2);
//! ```

#![warn(missing_docs)]

pub mod dlc;
mod error;
pub mod nwb;
mod specs;
mod text;
mod time;
mod uuid;

pub use dlc::write_dlc3d_csv;
pub use error::ExportError;
pub use nwb::{write_nwb, NwbInput, Timing};
pub use text::python_float_repr;
pub use time::normalize_rfc3339;
