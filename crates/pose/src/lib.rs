//! 3D poses and their files, the vocabulary that datasets, the model and the evaluation share:
//! a [`PoseSequence`] (named joints over numbered frames, NaN for missing values), the pose CSV
//! of ground truth, anipose's pose-3d CSV, NumPy `.npy` / `.npz` keypoint archives, the
//! discovered skeleton's `skeleton.toml`, and the train / test `split.toml`.
//!
//! ```
//! use pose::PoseSequence;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("s1.csv");
//! let poses = PoseSequence::new(vec!["nose".into()], vec![0, 1], vec![[1.0, 2.0, 3.0], [f64::NAN; 3]]).unwrap();
//! pose::write_pose_csv(&path, &poses).unwrap();
//! let back = pose::read_pose_csv(&path).unwrap();
//! assert_eq!(back.pose(0), &[[1.0, 2.0, 3.0]]);
//! assert!(back.has_missing(1));
//! ```

#![warn(missing_docs)]

pub mod csv;
mod error;
pub mod npy;
pub mod npz;
pub mod sequence;
pub mod skeleton;
pub mod split;

pub use csv::{read_pose3d_csv, read_pose_csv, write_pose3d_csv, write_pose_csv, Pose3d};
pub use error::FormatError;
pub use npz::{read_keypoint_archive, write_keypoint_archive, KeypointArchive};
pub use sequence::{PoseSequence, ShapeError};
pub use skeleton::{read_skeleton, write_skeleton, LearnedSkeleton, SkeletonEdge};
pub use split::{read_split, write_split, Split};
