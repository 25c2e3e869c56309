//! A session's keypoints as the labelled videos draw them, from a predictions folder: the
//! `.npz` (keypoints, skeleton and, since it is stored, confidence), else the anipose pose-3d
//! CSV (keypoints, `score` as confidence) with `skeleton.toml`.

use pose::PoseSequence;
use std::path::{Path, PathBuf};

/// What the videos draw for one session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionKeypoints {
    /// The file the keypoints were read from.
    pub source: PathBuf,
    /// Keypoints (world units) and the session frames they belong to.
    pub poses: PoseSequence,
    /// `[T * J]` confidence of each keypoint, when the files hold it.
    pub confidence: Option<Vec<f64>>,
    /// The skeleton's edges, weights divided by the largest (so in [0, 1]; 1 where unknown).
    pub edges: Vec<([usize; 2], f64)>,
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
fn csv_scores(path: &Path, poses: &PoseSequence) -> Result<Option<Vec<f64>>, pose::FormatError> {
    if !path.is_file() {
        return Ok(None);
    }
    let table = pose::read_pose3d_csv(path)?;
    let same = table.poses.frames == poses.frames && table.poses.joint_names == poses.joint_names;
    Ok((same && table.score.iter().any(|s| s.is_finite())).then_some(table.score))
}

/// The keypoints of `session` in `folder`; `None` when the folder has neither
/// `<session>.npz` nor `<session>.csv`.
pub fn read_session(
    folder: &Path,
    session: &str,
) -> Result<Option<SessionKeypoints>, pose::FormatError> {
    let npz = folder.join(format!("{session}.npz"));
    let csv = folder.join(format!("{session}.csv"));
    if npz.is_file() {
        let (archive, confidence) = pose::npz::read_scored_keypoint_archive(&npz)?;
        let confidence = match confidence {
            Some(c) => Some(c),
            None => csv_scores(&csv, &archive.keypoints)?,
        };
        return Ok(Some(SessionKeypoints {
            source: npz,
            edges: normalized(&archive.edges, &archive.edge_weights),
            poses: archive.keypoints,
            confidence,
        }));
    }
    if !csv.is_file() {
        return Ok(None);
    }
    let table = pose::read_pose3d_csv(&csv)?;
    let skeleton = folder.join(model::predictions::SKELETON);
    let mut edges = Vec::new();
    if skeleton.is_file() {
        let learned = pose::read_skeleton(&skeleton)?;
        let index = |name: &str| table.poses.joint_names.iter().position(|k| k == name);
        let (mut pairs, mut weights) = (Vec::new(), Vec::new());
        for edge in &learned.edges {
            if let (Some(a), Some(b)) = (index(&edge.a), index(&edge.b)) {
                pairs.push([a, b]);
                weights.push(edge.weight);
            }
        }
        edges = normalized(&pairs, &weights);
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
    }))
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
