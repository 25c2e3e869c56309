//! Differentiable drawing of the projected keypoints for the reconstruction decoder: edge
//! maps (a Gaussian of the closed-form point-to-segment distance per keypoint pair, times
//! the pair's learned weight, max over pairs) or, for the ablation, one Gaussian blob per
//! keypoint. Memory is pairs x h x w per view, and autograd keeps only h x w of it: no
//! pairs x h x w x h tensor is formed.
//!
//! Distances are measured in normalized coordinates, which are isotropic only for square
//! images (the model input is square); for a non-square grid a unit of x and of y differ.

use geometry::pixel::pixel_to_normalized;
use tch::{Device, Kind, Tensor};

/// The keypoint pairs (m, n), m < n, in row order: (0,1), (0,2), .., (1,2), ..
pub fn keypoint_pairs(keypoints: usize) -> Vec<(usize, usize)> {
    (0..keypoints)
        .flat_map(|m| (m + 1..keypoints).map(move |n| (m, n)))
        .collect()
}

/// `[extent]` normalized coordinates of the pixel centres along one image axis.
pub fn pixel_centres(extent: i64, kind: Kind, device: Device) -> Tensor {
    let centres: Vec<f64> = (0..extent)
        .map(|i| pixel_to_normalized(i as f64, extent as u32))
        .collect();
    Tensor::from_slice(&centres).to_kind(kind).to_device(device)
}

/// Edge map per view: `keypoints` `[N, V, J, 2]` (normalized), `pairs` of length P,
/// `weights` `[P]`, a `h` x `w` grid, Gaussian `variance` (normalized units squared)
/// -> `[N, V, 1, h, w]` = max_p w_p exp(-d_p^2 / (2 variance)).
///
/// The max passes its gradient to the strongest pair only, so that pair is found first
/// without autograd (the `[N, V, P, h, w]` tensors are transient), and the map is then
/// drawn with autograd from the strongest pair of each pixel alone: what autograd keeps
/// is `[N, V, h, w]`. Same values and gradients as the max over all pairs (at exact ties
/// the gradient goes to the first strongest pair).
pub fn edge_maps(
    keypoints: &Tensor,
    pairs: &[(usize, usize)],
    weights: &Tensor,
    (h, w): (i64, i64),
    variance: f64,
) -> Tensor {
    let size = keypoints.size();
    let (n, v) = (size[0], size[1]);
    let (kind, device) = (keypoints.kind(), keypoints.device());
    let index = |pick: fn(&(usize, usize)) -> usize| {
        let idx: Vec<i64> = pairs.iter().map(|p| pick(p) as i64).collect();
        Tensor::from_slice(&idx).to_device(device)
    };
    let (firsts, seconds) = (index(|p| p.0), index(|p| p.1));
    let xs = pixel_centres(w, kind, device);
    let ys = pixel_centres(h, kind, device);
    let strongest = tch::no_grad(|| {
        // Segment ends `[N, V, P, 1, 1, 2]` against pixels `[1, 1, 1, 1, w]` x `[.., h, 1]`.
        let ends = |idx: &Tensor| keypoints.index_select(2, idx).view([n, v, -1, 1, 1, 2]);
        let gaussians = segment_gaussians(
            &ends(&firsts),
            &ends(&seconds),
            &xs.view([1, 1, 1, 1, w]),
            &ys.view([1, 1, 1, h, 1]),
            variance,
        );
        (gaussians * weights.view([1, 1, -1, 1, 1])).argmax(2, false)
    });
    let chosen = strongest.view([-1]);
    // The ends of each pixel's strongest pair, `[N, V, h, w, 2]`.
    let ends = |idx: &Tensor| {
        let joints = idx
            .index_select(0, &chosen)
            .view([n, v, h * w, 1])
            .expand([n, v, h * w, 2], false);
        keypoints.gather(2, &joints, false).view([n, v, h, w, 2])
    };
    let gaussians = segment_gaussians(
        &ends(&firsts),
        &ends(&seconds),
        &xs.view([1, 1, 1, w]),
        &ys.view([1, 1, h, 1]),
        variance,
    );
    (gaussians * weights.index_select(0, &chosen).view([n, v, h, w])).view([n, v, 1, h, w])
}

/// exp(-d^2 / (2 variance)) of the distance d from pixel (x, y) to the segment a b, in
/// closed form; `a` and `b` end in a coordinate axis of 2, everything else broadcasts.
fn segment_gaussians(a: &Tensor, b: &Tensor, xs: &Tensor, ys: &Tensor, variance: f64) -> Tensor {
    let coordinate = |t: &Tensor, i: i64| t.select(-1, i);
    let (ax, ay) = (coordinate(a, 0), coordinate(a, 1));
    let abx = coordinate(b, 0) - &ax;
    let aby = coordinate(b, 1) - &ay;
    let apx = xs - &ax;
    let apy = ys - &ay;
    let length2 = (&abx * &abx + &aby * &aby).clamp_min(1e-12);
    let along = ((&apx * &abx + &apy * &aby) / &length2).clamp(0.0, 1.0);
    let dx = &apx - &along * &abx;
    let dy = &apy - &along * &aby;
    ((&dx * &dx + &dy * &dy) * (-0.5 / variance)).exp()
}

/// Gaussian blob per keypoint (point bottleneck): `[N, V, J, 2]` -> `[N, V, J, h, w]`.
pub fn point_maps(keypoints: &Tensor, (h, w): (i64, i64), variance: f64) -> Tensor {
    let (kind, device) = (keypoints.kind(), keypoints.device());
    let xs = pixel_centres(w, kind, device).view([1, 1, 1, 1, w]);
    let ys = pixel_centres(h, kind, device).view([1, 1, 1, h, 1]);
    let dx = xs - keypoints.select(-1, 0).unsqueeze(-1).unsqueeze(-1);
    let dy = ys - keypoints.select(-1, 1).unsqueeze(-1).unsqueeze(-1);
    ((&dx * &dx + &dy * &dy) * (-0.5 / variance)).exp()
}
