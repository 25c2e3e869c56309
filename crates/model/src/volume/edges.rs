//! Differentiable drawing of the projected keypoints for the reconstruction decoder: edge
//! maps (a Gaussian of the closed-form point-to-segment distance per keypoint pair, times
//! the pair's learned weight, max over pairs) or, for the ablation, one Gaussian blob per
//! keypoint. Memory is pairs x h x w per view: no pairs x h x w x h tensor is formed.
//! Keypoints that have no image in a view (behind the camera, or far beyond its edges: see
//! `project::Projection::drawn`) draw nothing in it, and get no gradient from it.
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

/// Edge map per view: `keypoints` `[N, V, J, 2]` (normalized), `drawn` `[N, V, J]` bool,
/// `pairs` of length P, `weights` `[P]`, a `h` x `w` grid, Gaussian `variance` (normalized
/// units squared) -> `[N, V, 1, h, w]` = max_p w_p v_p exp(-d_p^2 / (2 variance)), where v_p
/// is 1 when both ends of pair p draw in the view and 0 otherwise.
pub fn edge_maps(
    keypoints: &Tensor,
    drawn: &Tensor,
    pairs: &[(usize, usize)],
    weights: &Tensor,
    (h, w): (i64, i64),
    variance: f64,
) -> Tensor {
    let size = keypoints.size();
    let (n, v) = (size[0], size[1]);
    let index = |pick: fn(&(usize, usize)) -> usize| {
        let idx: Vec<i64> = pairs.iter().map(|p| pick(p) as i64).collect();
        Tensor::from_slice(&idx).to_device(keypoints.device())
    };
    // Segment ends a, b and direction ab, each `[N, V, P, 1, 1]` per coordinate.
    let ends = |idx: &Tensor| keypoints.index_select(2, idx).unsqueeze(-2).unsqueeze(-2);
    let (first, second) = (index(|p| p.0), index(|p| p.1));
    let a = ends(&first);
    let b = ends(&second);
    // `[N, V, P, 1, 1]`: the pair's weight where both ends draw in the view, else 0.
    let seen = drawn
        .index_select(2, &first)
        .logical_and(&drawn.index_select(2, &second))
        .to_kind(keypoints.kind());
    let pair_weights = (seen * weights.view([1, 1, -1]))
        .unsqueeze(-1)
        .unsqueeze(-1);
    let coordinate = |t: &Tensor, i: i64| t.select(-1, i);
    let (ax, ay) = (coordinate(&a, 0), coordinate(&a, 1));
    let abx = coordinate(&b, 0) - &ax;
    let aby = coordinate(&b, 1) - &ay;
    let (kind, device) = (keypoints.kind(), keypoints.device());
    let xs = pixel_centres(w, kind, device).view([1, 1, 1, 1, w]);
    let ys = pixel_centres(h, kind, device).view([1, 1, 1, h, 1]);
    // Pixel minus a: `[N, V, P, 1, w]` and `[N, V, P, h, 1]`, broadcast to `[N, V, P, h, w]`.
    let apx = &xs - &ax;
    let apy = &ys - &ay;
    let length2 = (&abx * &abx + &aby * &aby).clamp_min(1e-12);
    let along = ((&apx * &abx + &apy * &aby) / &length2).clamp(0.0, 1.0);
    let dx = &apx - &along * &abx;
    let dy = &apy - &along * &aby;
    let distance2 = &dx * &dx + &dy * &dy;
    let gaussian = (distance2 * (-0.5 / variance)).exp() * pair_weights;
    gaussian.amax(2, true).view([n, v, 1, h, w])
}

/// Gaussian blob per keypoint (point bottleneck): `[N, V, J, 2]` and `drawn` `[N, V, J]`
/// -> `[N, V, J, h, w]` (zero for the keypoints that do not draw in the view).
pub fn point_maps(keypoints: &Tensor, drawn: &Tensor, (h, w): (i64, i64), variance: f64) -> Tensor {
    let (kind, device) = (keypoints.kind(), keypoints.device());
    let xs = pixel_centres(w, kind, device).view([1, 1, 1, 1, w]);
    let ys = pixel_centres(h, kind, device).view([1, 1, 1, h, 1]);
    let dx = xs - keypoints.select(-1, 0).unsqueeze(-1).unsqueeze(-1);
    let dy = ys - keypoints.select(-1, 1).unsqueeze(-1).unsqueeze(-1);
    let seen = drawn.to_kind(kind).unsqueeze(-1).unsqueeze(-1);
    ((&dx * &dx + &dy * &dy) * (-0.5 / variance)).exp() * seen
}
