//! The subject's motion between consecutive frames, from the predicted keypoints alone: a
//! step is still when the keypoints' mean moves less than a share of the keypoints' own
//! spread per frame, moving otherwise.

use pose::PoseSequence;

/// Whether the subject moves over one step (frame `t` to frame `t + 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// The keypoints' mean moved less than the still threshold.
    Still,
    /// The keypoints' mean moved at least the still threshold.
    Moving,
    /// No keypoint is known in both frames (or the session's spread is unknown).
    Unknown,
}

/// One step between consecutive frames of a session.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// Row of the first frame in the pose sequence; the second is the next row.
    pub row: usize,
    /// Whether the subject moves over it.
    pub motion: Motion,
}

/// Euclidean distance of two points.
pub fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// True when the three coordinates are finite.
pub fn known(p: &[f64; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The keypoints' spread in one frame: the root-mean-square distance of the known keypoints
/// to their mean (`None` with fewer than two known).
fn frame_spread(pose: &[[f64; 3]]) -> Option<f64> {
    let known: Vec<&[f64; 3]> = pose.iter().filter(|p| known(p)).collect();
    if known.len() < 2 {
        return None;
    }
    let n = known.len() as f64;
    let mean = [0, 1, 2].map(|k| known.iter().map(|p| p[k]).sum::<f64>() / n);
    let squares: f64 = known.iter().map(|p| distance(p, &mean).powi(2)).sum();
    Some((squares / n).sqrt())
}

/// The keypoints' spread over a session: the median over frames of [`frame_spread`] (world
/// units; `None` when no frame has two known keypoints).
pub fn spread(poses: &PoseSequence) -> Option<f64> {
    let mut spreads: Vec<f64> = (0..poses.num_frames())
        .filter_map(|t| frame_spread(poses.pose(t)))
        .collect();
    locate::size::median(&mut spreads)
}

/// How far the keypoints' mean moves from `a` to `b` (the same keypoints, those known in
/// both frames); `None` when none is.
pub fn centre_speed(a: &[[f64; 3]], b: &[[f64; 3]]) -> Option<f64> {
    let moves: Vec<[f64; 3]> = a
        .iter()
        .zip(b)
        .filter(|(p, q)| known(p) && known(q))
        .map(|(p, q)| [q[0] - p[0], q[1] - p[1], q[2] - p[2]])
        .collect();
    if moves.is_empty() {
        return None;
    }
    let n = moves.len() as f64;
    let mean = [0, 1, 2].map(|k| moves.iter().map(|m| m[k]).sum::<f64>() / n);
    Some(distance(&mean, &[0.0; 3]))
}

/// Every step of `poses` between consecutive frame numbers (a gap in the frame numbers
/// breaks the sequence), still when the keypoints' mean moves less than `still_speed` times
/// `spread` per frame.
pub fn steps(poses: &PoseSequence, spread: Option<f64>, still_speed: f64) -> Vec<Step> {
    (0..poses.num_frames().saturating_sub(1))
        .filter(|&row| poses.frames[row + 1] == poses.frames[row] + 1)
        .map(|row| {
            let speed = centre_speed(poses.pose(row), poses.pose(row + 1));
            let motion = match (speed, spread) {
                (Some(v), Some(s)) if v < still_speed * s => Motion::Still,
                (Some(_), Some(_)) => Motion::Moving,
                _ => Motion::Unknown,
            };
            Step { row, motion }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sequence(frames: Vec<usize>, positions: Vec<[f64; 3]>, joints: usize) -> PoseSequence {
        PoseSequence::new(PoseSequence::keypoint_names(joints), frames, positions).unwrap()
    }

    #[test]
    fn the_spread_of_two_points_is_half_their_distance() {
        let poses = sequence(vec![0], vec![[0.0, 0.0, 0.0], [4.0, 0.0, 0.0]], 2);
        assert_eq!(spread(&poses), Some(2.0));
    }

    #[test]
    fn steps_are_classed_by_the_centre_speed_and_gaps_break_them() {
        // Two keypoints 4 apart (spread 2); the pair moves 0.01, then 1, then frames jump.
        let at = |x: f64| [[x, 0.0, 0.0], [x + 4.0, 0.0, 0.0]];
        let positions = [at(0.0), at(0.01), at(1.01), at(1.01)].concat();
        let poses = sequence(vec![0, 1, 2, 5], positions, 2);
        let found = steps(&poses, spread(&poses), 0.02);
        assert_eq!(
            found,
            vec![
                Step {
                    row: 0,
                    motion: Motion::Still
                },
                Step {
                    row: 1,
                    motion: Motion::Moving
                },
            ]
        );
    }

    #[test]
    fn a_step_without_known_keypoints_is_unknown() {
        let positions = vec![[0.0; 3], [1.0; 3], [f64::NAN; 3], [f64::NAN; 3]];
        let poses = sequence(vec![0, 1], positions, 2);
        assert_eq!(steps(&poses, Some(1.0), 0.02)[0].motion, Motion::Unknown);
    }
}
