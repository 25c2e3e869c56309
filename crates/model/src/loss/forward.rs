//! The forward-motion loss (ours, not in the paper): animals travel head first, so a keypoint
//! that leads the subject's travel in one frame pair should lead it in every pair, whichever
//! way the subject faces in the room. Without it, keypoints can follow the body's axis and pick
//! its end by a direction fixed in the room (measured: README, #11), which no linear map of the
//! keypoints turns back into a head and a tail.
//!
//! Per frame pair, the travel is the move of the keypoints' mean from t to t + k, and each
//! keypoint's lead is its offset from the mean along the travel (the two frames' offsets
//! averaged), in units of the keypoints' spread (RMS distance from their mean), so the loss
//! cannot be lowered by scaling the set. A running average of the leads, weighted by how far
//! the subject travelled, is the run's convention: which keypoints lead. A pair's agreement
//! is its leads projected on the convention's direction; its loss, weighted by
//! min(travel / spread, 1) so that standing still says nothing, is the negative log-likelihood
//! of that agreement when a share `p` of travel is head first and the rest backwards:
//! -ln(p sigmoid(a) + (1 - p) sigmoid(-a)). At p = 1 that is softplus(-a): a pair that leads
//! with the convention's front costs little, one turned end for end costs most and is pushed
//! towards the convention however clearly it disagrees. Below 1, a pair that clearly leads
//! with the back is explained as the subject backing up: its cost levels off at -ln(1 - p) and
//! its pull fades, while an undecided pair (agreement near 0) is still pushed towards the
//! convention. No label enters: only the keypoints.

use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

/// Below this norm the running convention has no direction yet and the loss is 0.
const NO_CONVENTION: f64 = 1e-9;

/// Running average, per keypoint, of its travel-weighted lead: the run's convention of which
/// keypoints lead. Plain numbers with no autograd history; the trainer checkpoints them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForwardAverages {
    /// Average weighted lead per keypoint (empty in checkpoints written before it existed).
    pub values: Vec<f64>,
    /// Whether a first batch has set the averages.
    pub seen: bool,
}

impl ForwardAverages {
    /// No sample yet for `keypoints` keypoints.
    pub fn new(keypoints: usize) -> Self {
        ForwardAverages {
            values: vec![0.0; keypoints],
            seen: false,
        }
    }

    /// avg <- momentum avg + (1 - momentum) batch_mean (the first batch sets the average).
    pub fn update(&mut self, batch_means: &[f64], momentum: f64) {
        for (value, &batch) in self.values.iter_mut().zip(batch_means) {
            *value = if self.seen {
                momentum * *value + (1.0 - momentum) * batch
            } else {
                batch
            };
        }
        self.seen = true;
    }
}

/// The forward-motion loss of keypoints `t`, `tk` `[N, J, 3]` (world units) against the
/// convention `averages`, when a share `forward_share` in (0.5, 1] of travel is head first,
/// and the batch mean of each keypoint's weighted lead (detached, for
/// [`ForwardAverages::update`]). The travel and its weight carry no gradient.
pub fn forward_loss(
    t: &Tensor,
    tk: &Tensor,
    averages: &ForwardAverages,
    forward_share: f64,
) -> (Tensor, Vec<f64>) {
    let kind = t.kind();
    let (centre_t, centre_tk) = (t.mean_dim(1, true, kind), tk.mean_dim(1, true, kind));
    let (offsets_t, offsets_tk) = (t - &centre_t, tk - &centre_tk);
    let squared = |offsets: &Tensor| offsets.square().sum_dim_intlist(-1, false, kind);
    let spread = ((squared(&offsets_t) + squared(&offsets_tk)).mean_dim(1, false, kind) * 0.5
        + 1e-12)
        .sqrt();
    let travel = (centre_tk - centre_t).detach().squeeze_dim(1);
    let distance = (travel.square().sum_dim_intlist(-1, false, kind) + 1e-12).sqrt();
    let direction = (&travel / distance.unsqueeze(-1)).unsqueeze(1);
    let weight = (&distance / spread.detach()).clamp_max(1.0);
    let leads = ((offsets_t + offsets_tk) * 0.5 * direction).sum_dim_intlist(-1, false, kind)
        / spread.unsqueeze(-1);
    let weighted = (&leads * weight.unsqueeze(-1)).detach();
    let batch_means =
        Vec::<f64>::try_from(weighted.mean_dim(0, false, Kind::Double)).unwrap_or_default();
    let norm = averages.values.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !averages.seen || norm < NO_CONVENTION || averages.values.len() != leads.size()[1] as usize {
        return (Tensor::zeros([], (kind, t.device())), batch_means);
    }
    let convention = Tensor::from_slice(&averages.values)
        .to_kind(kind)
        .to_device(t.device())
        / norm;
    let agreement = (leads * convention).sum_dim_intlist(-1, false, kind);
    let cost = if forward_share >= 1.0 {
        (-agreement).softplus()
    } else {
        let likelihood =
            agreement.sigmoid() * forward_share + (-agreement).sigmoid() * (1.0 - forward_share);
        -likelihood.log()
    };
    ((cost * weight).mean(kind), batch_means)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    /// Three keypoints on a line along x (head at +50, tail at -50), moved by `travel`.
    fn body(head_x: f64, travel: [f64; 3]) -> (Tensor, Tensor) {
        let t = Tensor::from_slice(&[head_x, 0.0, 0.0, 0.0, 0.0, 0.0, -head_x, 0.0, 0.0])
            .view([1, 3, 3]);
        let tk = &t + Tensor::from_slice(&travel).view([1, 1, 3]);
        (t, tk)
    }

    fn convention(values: &[f64]) -> ForwardAverages {
        ForwardAverages {
            values: values.to_vec(),
            seen: true,
        }
    }

    #[test]
    fn a_pair_turned_end_for_end_costs_more_than_one_that_leads_with_the_convention() {
        let head_first = convention(&[1.0, 0.0, -1.0]);
        let (t, tk) = body(50.0, [200.0, 0.0, 0.0]);
        let (along, _) = forward_loss(&t, &tk, &head_first, 1.0);
        let (t, tk) = body(-50.0, [200.0, 0.0, 0.0]);
        let (turned, _) = forward_loss(&t, &tk, &head_first, 1.0);
        // Spread: RMS distance 50 sqrt(2/3); leads +-sqrt(3/2); agreement +-sqrt(3).
        let agreement = 3f64.sqrt();
        let softplus = |x: f64| (1.0 + x.exp()).ln();
        assert!((along.double_value(&[]) - softplus(-agreement)).abs() < 1e-9);
        assert!((turned.double_value(&[]) - softplus(agreement)).abs() < 1e-9);
    }

    #[test]
    fn standing_still_says_nothing_and_a_short_move_says_little() {
        let head_first = convention(&[1.0, 0.0, -1.0]);
        let (t, tk) = body(-50.0, [0.0; 3]);
        let (still, means) = forward_loss(&t, &tk, &head_first, 1.0);
        assert!(
            still.double_value(&[]) < 1e-6,
            "{}",
            still.double_value(&[])
        );
        assert!(means.iter().all(|m| m.abs() < 1e-6), "{means:?}");
        // 20.41 of travel against a spread of 40.82: weight 0.5.
        let spread = 50.0 * (2.0f64 / 3.0).sqrt();
        let (t, tk) = body(-50.0, [spread / 2.0, 0.0, 0.0]);
        let (short, _) = forward_loss(&t, &tk, &head_first, 1.0);
        let softplus = |x: f64| (1.0 + x.exp()).ln();
        assert!((short.double_value(&[]) - 0.5 * softplus(3f64.sqrt())).abs() < 1e-9);
    }

    #[test]
    fn there_is_no_loss_before_a_convention_and_the_first_batch_sets_it() {
        let mut averages = ForwardAverages::new(3);
        let (t, tk) = body(50.0, [0.0, 300.0, 0.0]);
        let (loss, means) = forward_loss(&t, &tk, &averages, 1.0);
        assert_eq!(loss.double_value(&[]), 0.0);
        averages.update(&means, 0.99);
        assert_eq!(averages.values, means);
        averages.update(&[1.0, 1.0, 1.0], 0.5);
        assert!((averages.values[0] - (0.5 * means[0] + 0.5)).abs() < 1e-12);
    }

    #[test]
    fn scaling_the_keypoints_about_their_mean_leaves_the_loss_unchanged() {
        let head_first = convention(&[0.3, 0.5, -0.8]);
        let points = Tensor::from_slice(&[40.0, 5.0, 3.0, -10.0, 20.0, 0.0, -30.0, -25.0, 8.0])
            .view([1, 3, 3]);
        let travel = Tensor::from_slice(&[120.0, 60.0, 10.0]).view([1, 1, 3]);
        let loss = |scale: f64| {
            let centre = points.mean_dim(1, true, Kind::Double);
            let t = (&points - &centre) * scale + &centre;
            forward_loss(&t, &(&t + &travel), &head_first, 1.0)
                .0
                .double_value(&[])
        };
        assert!((loss(1.0) - loss(2.5)).abs() < 1e-9);
    }

    #[test]
    fn below_a_share_of_one_a_pair_backing_up_costs_at_most_minus_ln_of_the_rest_and_pulls_less() {
        let head_first = convention(&[1.0, 0.0, -1.0]);
        let sigmoid = |x: f64| 1.0 / (1.0 + (-x).exp());
        let agreement = 3f64.sqrt();
        let likelihood = |a: f64| -(0.8 * sigmoid(a) + 0.2 * sigmoid(-a)).ln();
        let cost = |head_x: f64, share: f64| {
            let (t, tk) = body(head_x, [200.0, 0.0, 0.0]);
            forward_loss(&t, &tk, &head_first, share)
                .0
                .double_value(&[])
        };
        assert!((cost(50.0, 0.8) - likelihood(agreement)).abs() < 1e-9);
        assert!((cost(-50.0, 0.8) - likelihood(-agreement)).abs() < 1e-9);
        assert!(cost(-50.0, 0.8) < -(0.2f64.ln()));
        assert!(cost(-50.0, 0.8) < cost(-50.0, 1.0) && cost(50.0, 0.8) > cost(50.0, 1.0));
        // The pull (gradient norm) of a pair that backs up, in a set not at an extremum of
        // its agreement: softplus's slope sigmoid(-a) at share 1, (2p - 1) sigmoid'(a) over
        // the likelihood below it, less than half as strong for any a < 0 at p = 0.8.
        let slope = |share: f64| {
            let points = Tensor::from_slice(&[40.0, 5.0, 3.0, -10.0, 20.0, 0.0, -30.0, -25.0, 8.0])
                .view([1, 3, 3]);
            let tk = &points - Tensor::from_slice(&[150.0, 80.0, 10.0]).view([1, 1, 3]);
            let t = points.copy().set_requires_grad(true);
            let agreed = convention(&[0.7, -0.2, -0.5]);
            forward_loss(&t, &tk, &agreed, share).0.backward();
            t.grad().norm().double_value(&[])
        };
        let (pull, full) = (slope(0.8), slope(1.0));
        assert!(pull > 0.0 && pull < full / 2.0, "{pull} against {full}");
    }

    /// The share of travel taken to be head first in the gradient check.
    const SHARE: f64 = 0.8;

    #[test]
    fn the_gradient_matches_finite_differences() {
        // Each probe moves one keypoint by +h and another by -h along one axis, so the mean,
        // and with it the travel (detached in autograd), stays; a travel longer than the
        // spread keeps the weight at its cap of 1, which has no gradient either way.
        let head_first = convention(&[0.7, -0.2, -0.5]);
        let points = Tensor::from_slice(&[40.0, 5.0, 3.0, -10.0, 20.0, 0.0, -30.0, -25.0, 8.0])
            .view([1, 3, 3]);
        let travel = Tensor::from_slice(&[150.0, 80.0, 10.0]).view([1, 1, 3]);
        let tk = &points + &travel;
        let t = points.copy().set_requires_grad(true);
        let (loss, _) = forward_loss(&t, &tk, &head_first, SHARE);
        loss.backward();
        let grad = t.grad();
        let h = 1e-4;
        for (a, b, axis) in [(0, 1, 0), (0, 2, 1), (1, 2, 2), (2, 0, 0)] {
            let moved = |delta: f64| {
                let bump = Tensor::zeros([1, 3, 3], (Kind::Double, Device::Cpu));
                let _ = bump.get(0).get(a).get(axis).fill_(delta);
                let _ = bump.get(0).get(b).get(axis).fill_(-delta);
                forward_loss(&(&points + bump), &tk, &head_first, SHARE)
                    .0
                    .double_value(&[])
            };
            let numeric = (moved(h) - moved(-h)) / (2.0 * h);
            let autograd = grad.double_value(&[0, a, axis]) - grad.double_value(&[0, b, axis]);
            assert!(
                (numeric - autograd).abs() < 1e-7,
                "keypoints {a}, {b}, axis {axis}: numeric {numeric}, autograd {autograd}"
            );
        }
    }
}
