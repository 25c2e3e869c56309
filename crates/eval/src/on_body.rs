//! Whether discovered keypoints sit on the body: the share of keypoints, over the scored
//! frames, that lie within a tolerance (15 % of the body length, and a tight 5 %) of the true
//! skeleton's nearest bone segment. Discovered keypoints that float off the body are ones the
//! decoder does not use; this says how many there are, with no regressor in between.

use crate::session::SessionPoses;
use serde::{Deserialize, Serialize};

/// The tolerance as a fraction of the body length.
pub const ON_BODY_FRACTION: f64 = 0.15;
/// The tight tolerance as a fraction of the body length (about a rodent trunk's radius).
pub const ON_BODY_TIGHT_FRACTION: f64 = 0.05;

/// The keypoints on the body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OnBody {
    /// Share in [0, 1] of (frame, keypoint) within `tolerance` of a bone.
    pub share: f64,
    /// The same per keypoint, `[J_pred]`.
    pub per_keypoint: Vec<f64>,
    /// The distance counted as on the body, world units.
    pub tolerance: f64,
    /// Frames counted (complete truth and prediction).
    pub frames: usize,
}

/// Distance from `p` to the segment `a`-`b` (3D).
pub fn segment_distance(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
    let ap: [f64; 3] = std::array::from_fn(|k| p[k] - a[k]);
    let length2: f64 = ab.iter().map(|v| v * v).sum();
    let along = if length2 > 0.0 {
        (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (0..3)
        .map(|k| (ap[k] - along * ab[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The share of keypoints of `sessions` within `tolerance` of a bone of the true skeleton
/// (`bones`: pairs of true-joint indices); frames matched by number, frames with a NaN in
/// the truth or the prediction left out. `None` when no frame counts or there is no bone.
pub fn on_body(
    sessions: &[SessionPoses],
    bones: &[(usize, usize)],
    tolerance: f64,
) -> Option<OnBody> {
    let keypoints = sessions.first()?.prediction.num_joints();
    let mut hits = vec![0usize; keypoints];
    let mut frames = 0;
    for session in sessions {
        let truth_rows = session.truth.frame_index().ok()?;
        for (row, &frame) in session.prediction.frames.iter().enumerate() {
            let Some(&truth_row) = truth_rows.get(&frame) else {
                continue;
            };
            if session.truth.has_missing(truth_row) || session.prediction.has_missing(row) {
                continue;
            }
            let joints = session.truth.pose(truth_row);
            if bones
                .iter()
                .any(|&(a, b)| a >= joints.len() || b >= joints.len())
            {
                return None;
            }
            frames += 1;
            for (k, p) in session.prediction.pose(row).iter().enumerate() {
                let nearest = bones
                    .iter()
                    .map(|&(a, b)| segment_distance(p, &joints[a], &joints[b]))
                    .fold(f64::INFINITY, f64::min);
                hits[k] += usize::from(nearest <= tolerance);
            }
        }
    }
    if frames == 0 || bones.is_empty() {
        return None;
    }
    let per_keypoint: Vec<f64> = hits.iter().map(|&h| h as f64 / frames as f64).collect();
    Some(OnBody {
        share: per_keypoint.iter().sum::<f64>() / keypoints as f64,
        per_keypoint,
        tolerance,
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pose::PoseSequence;

    #[test]
    fn the_distance_to_a_segment_is_to_its_nearest_point() {
        let (a, b) = ([0.0, 0.0, 0.0], [10.0, 0.0, 0.0]);
        assert_eq!(segment_distance(&[5.0, 3.0, 0.0], &a, &b), 3.0);
        assert_eq!(segment_distance(&[-4.0, 3.0, 0.0], &a, &b), 5.0);
        assert_eq!(segment_distance(&[13.0, 0.0, 4.0], &a, &b), 5.0);
        assert_eq!(segment_distance(&[1.0, 1.0, 1.0], &a, &a), 3f64.sqrt());
    }

    #[test]
    fn keypoints_near_a_bone_count_and_floating_ones_do_not() {
        let truth = PoseSequence::new(
            vec!["a".into(), "b".into()],
            vec![0, 1],
            vec![[0.0; 3], [100.0, 0.0, 0.0], [0.0; 3], [f64::NAN; 3]],
        )
        .unwrap();
        // Keypoint 0 on the bone, keypoint 1 floating 50 above it.
        let prediction = PoseSequence::new(
            vec!["kp00".into(), "kp01".into()],
            vec![0, 1],
            vec![[50.0, 2.0, 0.0], [50.0, 0.0, 50.0], [1.0; 3], [1.0; 3]],
        )
        .unwrap();
        let sessions = [SessionPoses {
            name: "s".into(),
            prediction,
            truth,
        }];
        let result = on_body(&sessions, &[(0, 1)], 15.0).unwrap();
        assert_eq!(result.frames, 1, "the frame with a NaN joint is left out");
        assert_eq!(result.per_keypoint, [1.0, 0.0]);
        assert_eq!(result.share, 0.5);
        assert!(on_body(&sessions, &[], 15.0).is_none());
        assert!(on_body(&sessions, &[(0, 5)], 15.0).is_none());
    }
}
