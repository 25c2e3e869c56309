//! Differentiable projection of world points into every view with the full camera model
//! (R, t, OpenCV pinhole distortion, K), straight to normalized image coordinates
//! (`geometry::pixel` convention, through `CameraTensors::k_normalized`).

use crate::volume::cameras::CameraTensors;
use tch::Tensor;

/// Depth (camera z, world units) below which a point counts as behind the camera.
pub const MIN_DEPTH: f64 = 1e-6;

/// World points seen from every view.
pub struct Projection {
    /// `[N, V, P, 2]` normalized image coordinates (x right, y down, [-1, 1] over the image).
    pub normalized: Tensor,
    /// `[N, V, P]` depth along the optical axis (camera z).
    pub depth: Tensor,
    /// `[N, V, P]` bool: in front of the camera and inside the radius where the radial
    /// distortion is monotonic (beyond it the polynomial folds back and lies).
    pub valid: Tensor,
}

/// Projects world points `[N, P, 3]` into every view of `cams` (S = 1 or S = N samples);
/// depths are clamped to [`MIN_DEPTH`] so points behind a camera give finite (flagged)
/// coordinates.
pub fn project_points(points: &Tensor, cams: &CameraTensors) -> Projection {
    let v = cams.views() as i64;
    let s = cams.sample_count() as i64;
    let camera = points.unsqueeze(1).matmul(&cams.r.transpose(-1, -2)) + cams.t.view([s, v, 1, 3]);
    let depth = camera.select(-1, 2);
    let z = depth.clamp_min(MIN_DEPTH);
    let x = camera.select(-1, 0) / &z;
    let y = camera.select(-1, 1) / &z;
    let coefficient = |i: i64| cams.distortion.select(2, i).view([s, v, 1]);
    let (k1, k2, p1, p2, k3) = (
        coefficient(0),
        coefficient(1),
        coefficient(2),
        coefficient(3),
        coefficient(4),
    );
    let r2 = &x * &x + &y * &y;
    let radial = (((&k3 * &r2 + &k2) * &r2 + &k1) * &r2) + 1.0;
    let xy = &x * &y;
    let xd = &x * &radial + &p1 * &xy * 2.0 + &p2 * (&r2 + &x * &x * 2.0);
    let yd = &y * &radial + &p1 * (&r2 + &y * &y * 2.0) + &p2 * &xy * 2.0;
    let monotonic = ((&k3 * &r2 * 7.0 + &k2 * 5.0) * &r2 + &k1 * 3.0) * &r2 + 1.0;
    let entry = |i: i64, j: i64| cams.k_normalized.select(2, i).select(2, j).view([s, v, 1]);
    let u = &xd * entry(0, 0) + &yd * entry(0, 1) + entry(0, 2);
    let w = &yd * entry(1, 1) + entry(1, 2);
    Projection {
        normalized: Tensor::stack(&[u, w], -1),
        valid: depth.gt(MIN_DEPTH).logical_and(&monotonic.gt(0.0)),
        depth,
    }
}
