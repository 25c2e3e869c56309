//! `skeleton.toml`: the discovered (learned) skeleton: the active edges with their learned
//! weights and mean 3D lengths.

use crate::error::{toml_problem, write_atomically, FormatError};
use crate::sequence::PoseSequence;
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::path::Path;

/// One active edge between two keypoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkeletonEdge {
    /// First keypoint's name.
    pub a: String,
    /// Second keypoint's name.
    pub b: String,
    /// Learned edge weight.
    pub weight: f64,
    /// Mean 3D length over the frames where both keypoints are finite, world units (NaN when
    /// there is none).
    pub mean_length: f64,
}

/// The discovered skeleton.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnedSkeleton {
    /// Keypoint names, in the model's order.
    pub keypoints: Vec<String>,
    /// Active edges.
    pub edges: Vec<SkeletonEdge>,
}

impl LearnedSkeleton {
    /// The skeleton of `edges` (keypoint index pairs, `[E]`) with `weights` (`[E]`), lengths
    /// measured on `poses`. `None` when the lengths differ or an index is out of range.
    pub fn measure(
        poses: &PoseSequence,
        edges: &[[usize; 2]],
        weights: &[f64],
    ) -> Option<LearnedSkeleton> {
        let j = poses.num_joints();
        if edges.len() != weights.len() || edges.iter().flatten().any(|&i| i >= j) {
            return None;
        }
        let edges = edges
            .iter()
            .zip(weights)
            .map(|(&[a, b], &weight)| {
                let (mut sum, mut count) = (0.0, 0usize);
                for t in 0..poses.num_frames() {
                    let pose = poses.pose(t);
                    let d = ((pose[a][0] - pose[b][0]).powi(2)
                        + (pose[a][1] - pose[b][1]).powi(2)
                        + (pose[a][2] - pose[b][2]).powi(2))
                    .sqrt();
                    if d.is_finite() {
                        sum += d;
                        count += 1;
                    }
                }
                SkeletonEdge {
                    a: poses.joint_names[a].clone(),
                    b: poses.joint_names[b].clone(),
                    weight,
                    mean_length: if count > 0 {
                        sum / count as f64
                    } else {
                        f64::NAN
                    },
                }
            })
            .collect();
        Some(LearnedSkeleton {
            keypoints: poses.joint_names.clone(),
            edges,
        })
    }

    /// The edges as keypoint index pairs; `None` when an edge names an unknown keypoint.
    pub fn edge_indices(&self) -> Option<Vec<[usize; 2]>> {
        let index = |name: &str| self.keypoints.iter().position(|k| k == name);
        self.edges
            .iter()
            .map(|e| Some([index(&e.a)?, index(&e.b)?]))
            .collect()
    }
}

/// Writes `skeleton.toml`.
pub fn write_skeleton(path: &Path, skeleton: &LearnedSkeleton) -> Result<(), FormatError> {
    let text = toml::to_string(skeleton).map_err(|source| FormatError::TomlEncode {
        path: path.to_path_buf(),
        what: "cannot encode the skeleton: ",
        source,
    })?;
    write_atomically(path, |out| {
        writeln!(
            out,
            "# Skeleton discovered by bkind3d: active edges, learned weights, mean 3D lengths \
             (world units)."
        )?;
        out.write_all(text.as_bytes())
    })
}

/// Reads `skeleton.toml`; every edge must name listed keypoints.
pub fn read_skeleton(path: &Path) -> Result<LearnedSkeleton, FormatError> {
    let text = fs::read_to_string(path).map_err(|e| FormatError::io(path, e))?;
    let skeleton: LearnedSkeleton =
        toml::from_str(&text).map_err(|e| FormatError::invalid(path, toml_problem(&text, &e)))?;
    if skeleton.edge_indices().is_none() {
        return Err(FormatError::invalid(
            path,
            "an edge names a keypoint not in `keypoints`",
        ));
    }
    Ok(skeleton)
}
