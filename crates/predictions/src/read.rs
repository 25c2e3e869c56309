//! Reading a predictions folder: a session's keypoints from the `.npz` (keypoints, skeleton
//! and, since it is stored, confidence), else from the anipose pose-3d CSV (keypoints, `score`
//! as confidence) with `skeleton.toml`; or only the keypoints of one such file.

use crate::SKELETON;
use pose::{FormatError, PoseSequence};
use std::path::{Path, PathBuf};

/// The per-session files keypoints are read from, by extension, in the order preferred: the
/// NumPy archive (full precision, the skeleton, the confidence), then the anipose pose-3d CSV.
pub const READ_EXTENSIONS: [&str; 2] = ["npz", "csv"];

/// One session's keypoints as a predictions folder holds them.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionKeypoints {
    /// The file the keypoints were read from.
    pub source: PathBuf,
    /// Keypoints (world units) and the session frames they belong to.
    pub poses: PoseSequence,
    /// `[T * J]` confidence of each keypoint, when the files hold it.
    pub confidence: Option<Vec<f64>>,
    /// The learned skeleton's keypoint pairs (none when the folder has no skeleton).
    pub edges: Vec<[usize; 2]>,
    /// The weight of each of [`SessionKeypoints::edges`].
    pub edge_weights: Vec<f64>,
}

impl SessionKeypoints {
    /// The skeleton's edges with their weights divided by the largest (so in [0, 1]; 1 where
    /// a weight is unknown): how strongly each is drawn.
    pub fn drawn_edges(&self) -> Vec<([usize; 2], f64)> {
        normalized(&self.edges, &self.edge_weights)
    }
}

/// Edges with weights divided by the largest finite one (1 where the weight is unknown).
fn normalized(edges: &[[usize; 2]], weights: &[f64]) -> Vec<([usize; 2], f64)> {
    let max = weights
        .iter()
        .copied()
        .filter(|w| w.is_finite())
        .fold(0.0f64, f64::max);
    edges
        .iter()
        .zip(weights)
        .map(|(&pair, &w)| {
            let w = if w.is_finite() && max > 0.0 {
                (w / max).max(0.0)
            } else {
                1.0
            };
            (pair, w)
        })
        .collect()
}

/// The pose-3d CSV's `score` when it holds the same frames and keypoints as `poses` and at
/// least one known value.
fn csv_scores(path: &Path, poses: &PoseSequence) -> Result<Option<Vec<f64>>, FormatError> {
    if !path.is_file() {
        return Ok(None);
    }
    let table = pose::read_pose3d_csv(path)?;
    let same = table.poses.frames == poses.frames && table.poses.joint_names == poses.joint_names;
    Ok((same && table.score.iter().any(|s| s.is_finite())).then_some(table.score))
}

/// The keypoints of `session` in the predictions folder `folder`; `None` when the folder has
/// none of its files ([`READ_EXTENSIONS`]).
pub fn read_session(folder: &Path, session: &str) -> Result<Option<SessionKeypoints>, FormatError> {
    let [npz, csv] = READ_EXTENSIONS.map(|ext| folder.join(format!("{session}.{ext}")));
    if npz.is_file() {
        let (archive, confidence) = pose::npz::read_scored_keypoint_archive(&npz)?;
        let confidence = match confidence {
            Some(c) => Some(c),
            None => csv_scores(&csv, &archive.keypoints)?,
        };
        return Ok(Some(SessionKeypoints {
            source: npz,
            poses: archive.keypoints,
            confidence,
            edges: archive.edges,
            edge_weights: archive.edge_weights,
        }));
    }
    if !csv.is_file() {
        return Ok(None);
    }
    let table = pose::read_pose3d_csv(&csv)?;
    let skeleton = folder.join(SKELETON);
    let (mut edges, mut edge_weights) = (Vec::new(), Vec::new());
    if skeleton.is_file() {
        let learned = pose::read_skeleton(&skeleton)?;
        let index = |name: &str| table.poses.joint_names.iter().position(|k| k == name);
        for edge in &learned.edges {
            if let (Some(a), Some(b)) = (index(&edge.a), index(&edge.b)) {
                edges.push([a, b]);
                edge_weights.push(edge.weight);
            }
        }
    }
    let confidence = table
        .score
        .iter()
        .any(|s| s.is_finite())
        .then_some(table.score);
    Ok(Some(SessionKeypoints {
        source: csv,
        poses: table.poses,
        confidence,
        edges,
        edge_weights,
    }))
}

/// Only the keypoints of one predictions file: a keypoint `.npz`, else a pose CSV (anipose
/// pose-3d or the ground-truth layout).
pub fn read_poses(file: &Path) -> Result<PoseSequence, FormatError> {
    if file.extension().is_some_and(|e| e == "npz") {
        Ok(pose::read_keypoint_archive(file)?.keypoints)
    } else {
        pose::read_pose_csv(file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_divided_by_the_largest_and_unknown_ones_drawn_full() {
        let edges = [[0, 1], [1, 2], [2, 3]];
        assert_eq!(
            normalized(&edges, &[2.0, 1.0, f64::NAN]),
            vec![([0, 1], 1.0), ([1, 2], 0.5), ([2, 3], 1.0)]
        );
    }
}
