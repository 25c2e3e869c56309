//! The floor under each keypoint's strongest edge weight: a keypoint whose edges have all
//! faded is no longer drawn, so nothing pulls it back onto the subject; raising its
//! strongest edge keeps it in the bottleneck.

use tch::{Kind, Tensor};
/// For each of `keypoints` keypoints whose pairs (`pairs`, one raw weight each in `raw`)
/// all weigh less than `floor`, sets the largest of them to `floor`, in place and outside
/// autograd. Returns how many keypoints were below the floor.
pub fn raise_strongest_edges(
    raw: &Tensor,
    pairs: &[(usize, usize)],
    keypoints: usize,
    floor: f64,
) -> usize {
    if pairs.is_empty() {
        return 0;
    }
    tch::no_grad(|| {
        let p = pairs.len();
        let mut incident = vec![false; keypoints * p];
        for (i, &(m, n)) in pairs.iter().enumerate() {
            incident[m * p + i] = true;
            incident[n * p + i] = true;
        }
        let incident = Tensor::from_slice(&incident)
            .view([keypoints as i64, p as i64])
            .to_device(raw.device());
        let (strongest, which) = raw
            .detach()
            .unsqueeze(0)
            .expand([keypoints as i64, p as i64], false)
            .masked_fill(&incident.logical_not(), f64::NEG_INFINITY)
            .max_dim(1, false);
        let below = strongest.lt(floor);
        let raised = below.sum(Kind::Int64).int64_value(&[]) as usize;
        if raised > 0 {
            let _ = raw
                .detach()
                .index_fill_(0, &which.masked_select(&below), floor);
        }
        raised
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(values: &[f64]) -> Tensor {
        Tensor::from_slice(values).to_kind(Kind::Float)
    }

    fn values(t: &Tensor) -> Vec<f64> {
        Vec::<f64>::try_from(t.to_kind(Kind::Double)).unwrap()
    }

    #[test]
    fn a_keypoint_with_every_edge_below_the_floor_gets_its_strongest_raised() {
        // Pairs of 3 keypoints: (0,1), (0,2), (1,2). Keypoint 0's edges weigh -2 and -1;
        // keypoints 1 and 2 keep the edge (1,2) at 3.
        let weights = raw(&[-2.0, -1.0, 3.0]);
        let raised = raise_strongest_edges(&weights, &[(0, 1), (0, 2), (1, 2)], 3, 1.0);
        assert_eq!(raised, 1);
        assert_eq!(values(&weights), vec![-2.0, 1.0, 3.0]);
    }

    #[test]
    fn weights_above_the_floor_are_left_alone() {
        let weights = raw(&[0.5, 2.0, -4.0, 1.5, -1.0, 0.75]);
        let pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
        assert_eq!(raise_strongest_edges(&weights, &pairs, 4, 0.5), 0);
        assert_eq!(values(&weights), vec![0.5, 2.0, -4.0, 1.5, -1.0, 0.75]);
    }

    #[test]
    fn two_faded_keypoints_sharing_their_strongest_edge_raise_it_once() {
        // Keypoints 2 and 3 have nothing above -1; their shared edge (2,3) is the strongest
        // of both. Keypoints 0 and 1 are held by (0,1).
        let weights = raw(&[2.0, -3.0, -3.0, -3.0, -3.0, -1.0]);
        let pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
        assert_eq!(raise_strongest_edges(&weights, &pairs, 4, 1.0), 2);
        assert_eq!(values(&weights), vec![2.0, -3.0, -3.0, -3.0, -3.0, 1.0]);
    }

    #[test]
    fn the_floor_keeps_gradients_flowing_into_the_raised_weight() {
        let weights = raw(&[-2.0, -1.0, 3.0]).set_requires_grad(true);
        raise_strongest_edges(&weights, &[(0, 1), (0, 2), (1, 2)], 3, 1.0);
        assert!(weights.requires_grad());
        (weights.softplus().sum(Kind::Float)).backward();
        let grad = values(&weights.grad());
        let expected = 1.0 / (1.0 + (-1.0f64).exp());
        assert!((grad[1] - expected).abs() < 1e-6, "{grad:?}");
    }
}
