//! The depth-map baseline's lifting on tensors: a depth map per view around the depth of the
//! cube's centre, each keypoint's expected depth under its heatmap, and the unprojection of
//! (image point, depth) into the world.

use crate::volume::cameras::CameraTensors;
use crate::volume::triangulate::undistort;
use tch::Tensor;

/// The depth maps reach this factor of the cube centre's depth either way (`tanh` bounds
/// them, so a keypoint never lands behind its camera or at infinity).
pub const DEPTH_RANGE: f64 = 2.0;

/// `[M, V, 1, h, w]` raw maps -> depths along each view's optical axis (world units): the
/// cube centre's depth in that view times `DEPTH_RANGE^tanh(raw)` (the centre's depth for a
/// raw 0).
pub fn depth_maps(raw: &Tensor, cams: &CameraTensors) -> Tensor {
    let v = cams.views() as i64;
    let s = cams.sample_count() as i64;
    let depth = cams.cube_centres_in_cameras().select(-1, 2);
    (raw.tanh() * DEPTH_RANGE.ln()).exp() * depth.view([s, v, 1, 1, 1])
}

/// World points `[M, V, J, 3]` of image points `[M, V, J, 2]` (normalized image coordinates)
/// at `depths` `[M, V, J]` along each view's optical axis: each view's own 3D keypoints.
pub fn unproject_points(points: &Tensor, depths: &Tensor, cams: &CameraTensors) -> Tensor {
    let v = cams.views() as i64;
    let s = cams.sample_count() as i64;
    let ideal = undistort(points, cams);
    let depths = depths.unsqueeze(-1);
    let camera = Tensor::cat(&[&ideal * &depths, depths], -1);
    // world = R^T (camera - t), as row vectors (camera - t) R.
    (camera - cams.t.view([s, v, 1, 3])).matmul(&cams.r)
}
