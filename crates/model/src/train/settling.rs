//! The label-free stopping rule of `train --steps auto` (`train.settle_percent`): at every
//! checkpoint the keypoints of a fixed probe of training frame sets are predicted, and the
//! change since the previous checkpoint that no affine map of the earlier keypoints explains
//! is measured in % of their spread about their centroid; training has settled once that
//! stayed below the threshold at [`SETTLED_CHECKPOINTS`] checkpoints in a row with the
//! constraints on. The evaluation's regressor maps keypoints to joints linearly, so a change
//! an affine map undoes (keypoints trading places, the set turning or stretching as one)
//! changes nothing it can find; what is left is what the network is still learning. Nothing
//! here reads ground truth: the probe is frames, the measure is the network's own keypoints.

use crate::train::sampling::Pair;
use tch::{Kind, Tensor};

/// `train.settle_percent` of `train --steps auto`.
pub const AUTO_SETTLE_PERCENT: f64 = 22.0;

/// Frame sets in the probe: spread evenly over the training pairs (many more than the 3 J + 1
/// unknowns per coordinate of the affine map).
pub const PROBE_FRAME_SETS: usize = 256;

/// Checkpoints in a row whose change must stay below the threshold.
pub const SETTLED_CHECKPOINTS: usize = 2;

/// The probe's pairs (their first frame sets are predicted): [`PROBE_FRAME_SETS`] of
/// `pairs`, evenly spaced (all of them when there are fewer).
pub fn probe_pairs(pairs: &[Pair]) -> Vec<Pair> {
    let n = pairs.len().min(PROBE_FRAME_SETS);
    (0..n).map(|i| pairs[i * pairs.len() / n]).collect()
}

/// The change from the keypoints `previous` to `current` (both `[P, J, 3]`) that the best
/// affine map of `previous` (least squares over the P frame sets, every coordinate from every
/// coordinate) does not explain: the root mean square residual per keypoint, in % of the
/// root mean square distance of `current`'s keypoints to their frame set's centroid. With
/// fewer than twice as many frame sets as the map has unknowns per coordinate (3 J + 1, a
/// probe of a very short recording), the map would fit anything: the plain change is
/// measured instead.
pub fn unexplained_percent(previous: &Tensor, current: &Tensor) -> f64 {
    let kind = Kind::Double;
    let size = current.size();
    let (p, j) = (size[0], size[1]);
    let before = previous.to_kind(kind).reshape([p, -1]);
    let now = current.to_kind(kind);
    let y = now.reshape([p, -1]);
    let fitted = if p >= 2 * (3 * j + 1) {
        let ones = Tensor::ones([p, 1], (kind, previous.device()));
        let x = Tensor::cat(&[&before, &ones], 1);
        let (map, _, _, _) = x.linalg_lstsq(&y, None::<f64>, "gelsd");
        x.matmul(&map)
    } else {
        before
    };
    let residual = (fitted - &y).square().sum(kind).double_value(&[]);
    let spread = (&now - now.mean_dim(1, true, kind))
        .square()
        .sum(kind)
        .double_value(&[]);
    if spread > 0.0 {
        100.0 * (residual / spread).sqrt()
    } else {
        f64::INFINITY
    }
}

/// What the rule has seen so far.
#[derive(Debug)]
pub struct Settling {
    threshold_percent: f64,
    previous: Option<Tensor>,
    calm: usize,
    /// Each checkpoint's step and unexplained change (`None` at the first, with nothing to
    /// compare).
    pub record: Vec<(u64, Option<f64>)>,
}

impl Settling {
    /// A rule that settles below `threshold_percent` (> 0).
    pub fn new(threshold_percent: f64) -> Settling {
        Settling {
            threshold_percent,
            previous: None,
            calm: 0,
            record: Vec::new(),
        }
    }

    /// Takes the probe's keypoints `[P, J, 3]` at the checkpoint of `step` (`constraints`:
    /// whether they are on); returns whether training has settled.
    pub fn observe(&mut self, step: u64, keypoints: Tensor, constraints: bool) -> bool {
        let change = self
            .previous
            .as_ref()
            .map(|previous| unexplained_percent(previous, &keypoints));
        self.previous = Some(keypoints);
        self.record.push((step, change));
        match change {
            Some(change) if constraints && change < self.threshold_percent => self.calm += 1,
            _ => self.calm = 0,
        }
        self.calm >= SETTLED_CHECKPOINTS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(i: usize) -> Pair {
        Pair {
            first: i as i64,
            second: i as i64 + 1,
            session: 0,
            frame: i,
        }
    }

    #[test]
    fn the_probe_spreads_over_the_pairs() {
        let pairs: Vec<Pair> = (0..1000).map(pair).collect();
        let probe = probe_pairs(&pairs);
        assert_eq!(probe.len(), PROBE_FRAME_SETS);
        assert_eq!(
            (probe[0].frame, probe[1].frame, probe[255].frame),
            (0, 3, 996)
        );
        assert_eq!(probe_pairs(&pairs[..5]).len(), 5);
    }

    #[test]
    fn an_affine_change_is_explained_and_noise_is_not() {
        tch::manual_seed(3);
        let previous = Tensor::randn([64, 4, 3], (Kind::Double, tch::Device::Cpu));
        // Keypoints trading places, the set turned, stretched and shifted: all explained.
        let turned =
            Tensor::from_slice(&[0.0, -2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.5]).view([3, 3]);
        let mapped = previous
            .index_select(1, &Tensor::from_slice(&[2i64, 0, 3, 1]))
            .matmul(&turned)
            + 7.0;
        assert!(unexplained_percent(&previous, &mapped) < 1e-6);
        // Noise of 0.1 per coordinate against a spread of about 1.5: about 10 %.
        let noise = Tensor::randn([64, 4, 3], (Kind::Double, tch::Device::Cpu)) * 0.1;
        let noisy = &previous + noise;
        let found = unexplained_percent(&previous, &noisy);
        assert!((5.0..15.0).contains(&found), "{found}");
    }

    #[test]
    fn a_short_probe_measures_the_plain_change() {
        // Two keypoints 2 apart (spread 1) in 3 frame sets, all moved by 0.1: 10 %.
        let a = Tensor::from_slice(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0])
            .view([1, 2, 3])
            .repeat([3, 1, 1]);
        let b = &a + Tensor::from_slice(&[0.0, 0.1, 0.0]).view([1, 1, 3]);
        assert!((unexplained_percent(&a, &b) - 10.0).abs() < 1e-9);
    }

    #[test]
    fn settles_after_two_calm_checkpoints_with_the_constraints_on() {
        tch::manual_seed(4);
        let base = Tensor::randn([64, 4, 3], (Kind::Double, tch::Device::Cpu));
        let noisy =
            |by: f64| &base + Tensor::randn([64, 4, 3], (Kind::Double, tch::Device::Cpu)) * by;
        let mut rule = Settling::new(5.0);
        assert!(!rule.observe(500, noisy(0.0), true), "nothing to compare");
        assert!(!rule.observe(1000, noisy(0.001), false), "constraints off");
        assert!(
            !rule.observe(1500, noisy(0.001), true),
            "one calm checkpoint"
        );
        let far = noisy(1.0);
        assert!(!rule.observe(2000, far.copy(), true), "changed");
        assert!(!rule.observe(2500, far.copy(), true), "calm again: one");
        assert!(rule.observe(3000, far.copy(), true), "two");
        assert_eq!(rule.record[0], (500, None));
        assert!(rule.record[3].1.unwrap() > 5.0);
    }
}
