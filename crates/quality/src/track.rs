//! The figures of a keypoint track over time: temporal jitter (how far each keypoint moves
//! per frame, split by whether the subject is still or moving) and swaps (two keypoints
//! trading places between consecutive frames), counted so that sessions add up.

use crate::motion::{distance, known, spread, steps, Motion};
use crate::QualityOptions;
use pose::PoseSequence;

/// Every pair `[a, b]` with `a < b` of `joints` keypoints, in the order the tallies keep.
pub fn pairs(joints: usize) -> Vec<[usize; 2]> {
    (0..joints)
        .flat_map(|a| (a + 1..joints).map(move |b| [a, b]))
        .collect()
}

/// True when keypoints `a` and `b` swap from frame `0` to `1` under `options`: matching them
/// crossed (`a1` to `b0`, `b1` to `a0`) costs less than `options.swap_ratio` times the
/// straight matching, and saves at least `options.swap_margin` times the keypoints' spread.
pub fn swapped(
    [a0, b0]: [&[f64; 3]; 2],
    [a1, b1]: [&[f64; 3]; 2],
    spread: f64,
    options: &QualityOptions,
) -> bool {
    let straight = distance(a1, a0) + distance(b1, b0);
    let crossed = distance(a1, b0) + distance(b1, a0);
    crossed < options.swap_ratio * straight && straight - crossed >= options.swap_margin * spread
}

/// The track figures of one or more sessions, as counts and samples that add up.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackTally {
    /// Keypoint names.
    pub names: Vec<String>,
    /// Per keypoint, its distance moved over each still step (world units).
    pub still: Vec<Vec<f64>>,
    /// Per keypoint, its distance moved over each moving step.
    pub moving: Vec<Vec<f64>>,
    /// Per pair of [`pairs`], the steps where both keypoints are known in both frames.
    pub pair_steps: Vec<usize>,
    /// Per pair of [`pairs`], the steps where they swap.
    pub pair_swaps: Vec<usize>,
    /// Per keypoint, the steps where it takes part in a swap.
    pub keypoint_swaps: Vec<usize>,
    /// Steps where at least one pair could be checked for a swap.
    pub checked_steps: usize,
    /// Steps where at least one pair swaps.
    pub swap_steps: usize,
}

impl TrackTally {
    /// An empty tally of keypoints `names`.
    pub fn new(names: &[String]) -> Self {
        let joints = names.len();
        let pair_count = pairs(joints).len();
        TrackTally {
            names: names.to_vec(),
            still: vec![Vec::new(); joints],
            moving: vec![Vec::new(); joints],
            pair_steps: vec![0; pair_count],
            pair_swaps: vec![0; pair_count],
            keypoint_swaps: vec![0; joints],
            checked_steps: 0,
            swap_steps: 0,
        }
    }

    /// The tally of one session's keypoints.
    pub fn of(poses: &PoseSequence, options: &QualityOptions) -> Self {
        let mut tally = TrackTally::new(&poses.joint_names);
        let spread = spread(poses);
        let all_pairs = pairs(poses.num_joints());
        for step in steps(poses, spread, options.still_speed) {
            let (before, after) = (poses.pose(step.row), poses.pose(step.row + 1));
            let samples = match step.motion {
                Motion::Still => &mut tally.still,
                Motion::Moving => &mut tally.moving,
                Motion::Unknown => continue,
            };
            for (j, (p, q)) in before.iter().zip(after).enumerate() {
                if known(p) && known(q) {
                    samples[j].push(distance(p, q));
                }
            }
            let Some(spread) = spread else { continue };
            let mut checked = false;
            let mut swapping = vec![false; poses.num_joints()];
            for (i, &[a, b]) in all_pairs.iter().enumerate() {
                let four = [before[a], before[b], after[a], after[b]];
                if !four.iter().all(known) {
                    continue;
                }
                checked = true;
                tally.pair_steps[i] += 1;
                if swapped([&four[0], &four[1]], [&four[2], &four[3]], spread, options) {
                    tally.pair_swaps[i] += 1;
                    swapping[a] = true;
                    swapping[b] = true;
                }
            }
            for (count, &swaps) in tally.keypoint_swaps.iter_mut().zip(&swapping) {
                *count += usize::from(swaps);
            }
            tally.checked_steps += usize::from(checked);
            tally.swap_steps += usize::from(swapping.contains(&true));
        }
        tally
    }

    /// Adds `other` (a tally of the same keypoints) to this one.
    pub fn add(&mut self, other: &TrackTally) {
        let extend = |mine: &mut Vec<Vec<f64>>, theirs: &[Vec<f64>]| {
            for (m, t) in mine.iter_mut().zip(theirs) {
                m.extend_from_slice(t);
            }
        };
        extend(&mut self.still, &other.still);
        extend(&mut self.moving, &other.moving);
        let sum = |mine: &mut [usize], theirs: &[usize]| {
            for (m, t) in mine.iter_mut().zip(theirs) {
                *m += t;
            }
        };
        sum(&mut self.pair_steps, &other.pair_steps);
        sum(&mut self.pair_swaps, &other.pair_swaps);
        sum(&mut self.keypoint_swaps, &other.keypoint_swaps);
        self.checked_steps += other.checked_steps;
        self.swap_steps += other.swap_steps;
    }

    /// Still steps and moving steps counted (those with a known keypoint).
    pub fn step_counts(&self) -> [usize; 2] {
        [&self.still, &self.moving].map(|samples| samples.iter().map(Vec::len).max().unwrap_or(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::median_of;

    /// Two keypoints 100 apart whose pair walks along x by `walk` per frame, each shaken along
    /// y by +-`shake` in opposite directions (alternating per frame, so each moves `2 * shake`
    /// across and their mean does not shake).
    fn walking(frames: usize, walk: f64, shake: f64) -> PoseSequence {
        let positions = (0..frames)
            .flat_map(|t| {
                let x = walk * t as f64;
                let y = if t % 2 == 0 { shake } else { -shake };
                [[x, y, 0.0], [x + 100.0, -y, 0.0]]
            })
            .collect();
        PoseSequence::new(
            PoseSequence::keypoint_names(2),
            (0..frames).collect(),
            positions,
        )
        .unwrap()
    }

    #[test]
    fn a_shaking_still_track_has_twice_its_shake_as_jitter() {
        // Spread 50, still threshold 0.02 * 50 = 1 per frame: a walk of 0.5 is still.
        let tally = TrackTally::of(&walking(21, 0.5, 2.0), &QualityOptions::default());
        assert_eq!(tally.step_counts(), [20, 0]);
        let expected = (0.5f64.powi(2) + 4.0f64.powi(2)).sqrt();
        for samples in &tally.still {
            approx::assert_relative_eq!(median_of(samples).unwrap(), expected, epsilon = 1e-12);
        }
        assert_eq!(tally.swap_steps, 0);
        assert_eq!(tally.checked_steps, 20);
    }

    #[test]
    fn a_walking_track_is_moving() {
        let tally = TrackTally::of(&walking(11, 10.0, 0.0), &QualityOptions::default());
        assert_eq!(tally.step_counts(), [0, 10]);
        approx::assert_relative_eq!(median_of(&tally.moving[1]).unwrap(), 10.0);
    }

    #[test]
    fn a_planted_swap_is_found_once_per_crossing() {
        // Three keypoints at rest; keypoints 0 and 2 trade places from frame 3 to 4 (and
        // stay traded), with a little noise that is no swap.
        let poses = PoseSequence::new(
            PoseSequence::keypoint_names(3),
            (0..8).collect(),
            (0..8)
                .flat_map(|t| {
                    let y = if t % 2 == 0 { 0.3 } else { -0.3 };
                    let (a, c) = if t < 4 { (0.0, 100.0) } else { (100.0, 0.0) };
                    [[a, y, 0.0], [50.0, 40.0 + y, 0.0], [c, y, 0.0]]
                })
                .collect(),
        )
        .unwrap();
        let tally = TrackTally::of(&poses, &QualityOptions::default());
        assert_eq!(pairs(3), vec![[0, 1], [0, 2], [1, 2]]);
        assert_eq!(tally.pair_steps, vec![7, 7, 7]);
        assert_eq!(tally.pair_swaps, vec![0, 1, 0]);
        assert_eq!(tally.keypoint_swaps, vec![1, 0, 1]);
        assert_eq!((tally.swap_steps, tally.checked_steps), (1, 7));
    }

    #[test]
    fn two_keypoints_on_one_spot_do_not_swap_by_noise() {
        let positions = (0..6)
            .flat_map(|t| {
                let e = if t % 2 == 0 { 0.2 } else { -0.2 };
                [[e, 0.0, 0.0], [-e, 0.0, 0.0], [0.0, 60.0, 0.0]]
            })
            .collect();
        let poses = PoseSequence::new(PoseSequence::keypoint_names(3), (0..6).collect(), positions)
            .unwrap();
        let tally = TrackTally::of(&poses, &QualityOptions::default());
        assert_eq!(tally.pair_swaps, vec![0, 0, 0]);
    }

    #[test]
    fn tallies_of_sessions_add_up() {
        let options = QualityOptions::default();
        let one = TrackTally::of(&walking(5, 0.5, 1.0), &options);
        let mut both = one.clone();
        both.add(&one);
        assert_eq!(both.step_counts(), [8, 0]);
        assert_eq!(both.checked_steps, 8);
    }
}
