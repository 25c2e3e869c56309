//! The triangulation baseline's lifting on tensors: a 2D spatial soft-argmax of each view's
//! heatmaps, and a differentiable DLT of the detected points across views.
//!
//! The DLT writes the same two equations per view as `geometry::triangulate` (view i's pixel
//! rows `w_i (u P_3 - P_1)` and `w_i (v P_3 - P_2)`, here as the focal length in pixels times
//! the rows of the undistorted normalized camera coordinates, P = [R | t]), relative to the
//! cube's centre, and solves them as a 3x3 least-squares system rather than by the SVD of the
//! 4-column homogeneous system: the same point wherever the views agree, a smooth gradient
//! through `linalg_solve` where the SVD's is unstable near repeated singular values, float32
//! numbers of order one, and a solution that does not depend on where the world's origin is
//! (the SVD's unit-norm constraint on the homogeneous point does). With half a pixel of
//! noise the two land 0.1 to 4 mm apart, 3 to 7 mm from the true point, this one the closer
//! each time (`tests/baseline_geometry.rs`).

use crate::volume::cameras::CameraTensors;
use tch::Tensor;

/// Ridge added to the diagonal of each point's normal equations: it keeps a point seen by
/// fewer than two views (or by parallel rays) finite, at the cube's centre, and biases a
/// well-seen point by about 1e-6 of its distance to the centre.
const RIDGE: f64 = 1e-6;

/// Fixed-point iterations of the undistortion (OpenCV's `undistortPoints` scheme).
const UNDISTORT_ITERATIONS: usize = 20;

/// Each view's keypoints from its own heatmaps.
pub struct Detections {
    /// `[M, V, J, 2]` normalized image coordinates of the expected heatmap cell centre.
    pub points: Tensor,
    /// `[M, V, J]` largest cell probability of each spatial softmax (detached).
    pub peak: Tensor,
    /// `[M, V, J, h, w]` the spatial softmax of each map.
    pub probabilities: Tensor,
}

/// Spatial softmax of heatmaps `[M, V, J, h, w]` over each map's cells and the expected cell
/// centre, in normalized image coordinates (`geometry::pixel`: cell i of w spans
/// `[2 i / w - 1, 2 (i + 1) / w - 1]`).
pub fn spatial_soft_argmax(heatmaps: &Tensor) -> Detections {
    let size = heatmaps.size();
    let (h, w) = (size[3], size[4]);
    let options = (heatmaps.kind(), heatmaps.device());
    let probabilities = heatmaps
        .flatten(3, 4)
        .softmax(-1, heatmaps.kind())
        .view([size[0], size[1], size[2], h, w]);
    let centres = |cells: i64| (Tensor::arange(cells, options) + 0.5) * (2.0 / cells as f64) - 1.0;
    let kind = heatmaps.kind();
    let x = (probabilities.sum_dim_intlist(3, false, kind) * centres(w))
        .sum_dim_intlist(-1, false, kind);
    let y = (probabilities.sum_dim_intlist(4, false, kind) * centres(h))
        .sum_dim_intlist(-1, false, kind);
    Detections {
        points: Tensor::stack(&[x, y], -1),
        peak: probabilities.detach().flatten(3, 4).amax(-1, false),
        probabilities,
    }
}

/// Normalized image coordinates `[M, V, P, 2]` -> ideal normalized camera coordinates (the
/// inverse of `project::project_points` after the division by depth).
pub fn undistort(points: &Tensor, cams: &CameraTensors) -> Tensor {
    let entry = |i, j| cams.k_normalized_entry(i, j);
    let yd = (points.select(-1, 1) - entry(1, 2)) / entry(1, 1);
    let xd = (points.select(-1, 0) - entry(0, 2) - &yd * entry(0, 1)) / entry(0, 0);
    let [k1, k2, p1, p2, k3] = cams.distortion_terms();
    let (mut x, mut y) = (xd.shallow_clone(), yd.shallow_clone());
    for _ in 0..UNDISTORT_ITERATIONS {
        let r2 = &x * &x + &y * &y;
        let radial = ((&k3 * &r2 + &k2) * &r2 + &k1) * &r2 + 1.0;
        let xy = &x * &y;
        let dx = &p1 * &xy * 2.0 + &p2 * (&r2 + &x * &x * 2.0);
        let dy = &p1 * (&r2 + &y * &y * 2.0) + &p2 * &xy * 2.0;
        x = (&xd - dx) / &radial;
        y = (&yd - dy) / &radial;
    }
    Tensor::stack(&[x, y], -1)
}

/// World points `[M, J, 3]` from their detections in every view: `points` `[M, V, J, 2]`
/// normalized image coordinates, `weights` `[M, V, J]` (each view's rows scaled by its
/// weight, as `geometry::triangulate`; 0 drops the view). The cameras hold 1 or M samples.
pub fn triangulate(points: &Tensor, weights: &Tensor, cams: &CameraTensors) -> Tensor {
    let v = cams.views() as i64;
    let s = cams.sample_count() as i64;
    let kind = points.kind();
    let ideal = undistort(points, cams);
    // Camera coordinates of each sample's cube centre: the unknown is the offset from it.
    let t = cams.cube_centres_in_cameras().view([s, v, 1, 3]);
    let r = cams.r.view([s, v, 1, 3, 3]);
    // Each image axis's equation: its normal-equation terms (row row^T, row value).
    let (outers, products): (Vec<Tensor>, Vec<Tensor>) = (0..2)
        .map(|axis| {
            // The pixel DLT's row is the focal length (in input pixels) times this one: scaling
            // by it weighs a pixel of disagreement alike in every view, as `geometry` does.
            let focal = cams.k.select(2, axis).select(2, axis).view([s, v, 1, 1]);
            let weights = weights.unsqueeze(-1) * focal;
            let coordinate = ideal.select(-1, axis).unsqueeze(-1);
            let row = (&coordinate * r.select(-2, 2) - r.select(-2, axis)) * &weights;
            let value = (t.select(-1, axis).unsqueeze(-1)
                - &coordinate * t.select(-1, 2).unsqueeze(-1))
                * &weights;
            (row.unsqueeze(-1) * row.unsqueeze(-2), &row * &value)
        })
        .unzip();
    let normal = (&outers[0] + &outers[1]).sum_dim_intlist(1, false, kind);
    let right = (&products[0] + &products[1]).sum_dim_intlist(1, false, kind);
    let ridge = Tensor::eye(3, (kind, points.device())) * RIDGE;
    let offset =
        Tensor::linalg_solve(&(normal + ridge), &right.unsqueeze(-1), true).squeeze_dim(-1);
    offset + cams.cube_centres.view([s, 1, 3])
}
