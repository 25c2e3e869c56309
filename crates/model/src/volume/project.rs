//! Differentiable projection of world points into every view with the full camera model
//! (R, t, OpenCV pinhole distortion, K), straight to normalized image coordinates
//! (`geometry::pixel` convention, through `CameraTensors::k_normalized`).
//!
//! A point behind a camera, or beyond the radius where the radial distortion is monotonic,
//! has no image: its coordinates are a fixed point outside the image ([`OUTSIDE`]) with no
//! gradient, and every value on its way there stays finite (the division and the distortion
//! polynomial run on placeholders), so that no NaN or huge gradient leaks through the
//! masked branch.
//!
//! A valid point outside the image still draws: its Gaussian's tail and its segments to
//! other keypoints cross the image, and that is what pulls a keypoint back into view. Only
//! points beyond [`DRAW_EXTENT`] (near the camera's plane, where coordinates and gradients
//! grow without bound) are left out.

use crate::volume::cameras::CameraTensors;
use tch::Tensor;

/// Depth (camera z, world units) below which a point counts as behind the camera.
pub const MIN_DEPTH: f64 = 1e-6;

/// The normalized coordinate (x and y) given to points that have no image.
pub const OUTSIDE: f64 = 3.0;

/// Normalized half-extent (x and y) within which a valid point draws: the image spans
/// [-1, 1], so a point may lie an image width beyond either edge.
pub const DRAW_EXTENT: f64 = 3.0;

/// World points seen from every view.
pub struct Projection {
    /// `[N, V, P, 2]` normalized image coordinates (x right, y down, [-1, 1] over the image);
    /// [`OUTSIDE`] (without gradient) where not `valid`.
    pub normalized: Tensor,
    /// `[N, V, P]` depth along the optical axis (camera z).
    pub depth: Tensor,
    /// `[N, V, P]` bool: in front of the camera and inside the radius where the radial
    /// distortion is monotonic (beyond it the polynomial folds back and lies).
    pub valid: Tensor,
    /// `[N, V, P]` bool: `valid` and within [`DRAW_EXTENT`] (|x|, |y| <= 3): the points
    /// that draw in the view.
    pub drawn: Tensor,
}

/// Projects world points `[N, P, 3]` into every view of `cams` (S = 1 or S = N samples).
pub fn project_points(points: &Tensor, cams: &CameraTensors) -> Projection {
    let v = cams.views() as i64;
    let s = cams.sample_count() as i64;
    let camera = points.unsqueeze(1).matmul(&cams.r.transpose(-1, -2)) + cams.t.view([s, v, 1, 3]);
    let depth = camera.select(-1, 2);
    let in_front = depth.gt(MIN_DEPTH);
    let z = depth.where_self(&in_front, &depth.ones_like());
    let x = camera.select(-1, 0) / &z;
    let y = camera.select(-1, 1) / &z;
    let [k1, k2, p1, p2, k3] = cams.distortion_terms();
    let valid = tch::no_grad(|| {
        let r2 = &x * &x + &y * &y;
        let monotonic = ((&k3 * &r2 * 7.0 + &k2 * 5.0) * &r2 + &k1 * 3.0) * &r2 + 1.0;
        in_front.logical_and(&monotonic.gt(0.0))
    });
    // Placeholders (0) where there is no image: the polynomial stays finite there.
    let zero = x.zeros_like();
    let x = x.where_self(&valid, &zero);
    let y = y.where_self(&valid, &zero);
    let r2 = &x * &x + &y * &y;
    let radial = (((&k3 * &r2 + &k2) * &r2 + &k1) * &r2) + 1.0;
    let xy = &x * &y;
    let xd = &x * &radial + &p1 * &xy * 2.0 + &p2 * (&r2 + &x * &x * 2.0);
    let yd = &y * &radial + &p1 * (&r2 + &y * &y * 2.0) + &p2 * &xy * 2.0;
    let entry = |i, j| cams.k_normalized_entry(i, j);
    let u = &xd * entry(0, 0) + &yd * entry(0, 1) + entry(0, 2);
    let w = &yd * entry(1, 1) + entry(1, 2);
    let outside = Tensor::full_like(&u, OUTSIDE);
    let normalized = Tensor::stack(
        &[
            u.where_self(&valid, &outside),
            w.where_self(&valid, &outside),
        ],
        -1,
    );
    let drawn = tch::no_grad(|| {
        let near = normalized.abs().le(DRAW_EXTENT).all_dim(-1, false);
        valid.logical_and(&near)
    });
    Projection {
        normalized,
        valid,
        drawn,
        depth,
    }
}
