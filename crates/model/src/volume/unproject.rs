//! Unprojection of every view's heatmap into the cube and softmax aggregation over views:
//! each voxel centre is projected (with distortion) into each view once per camera set, and
//! all maps are sampled by ONE bilinear `grid_sample` (align_corners = false, the
//! `geometry::pixel` convention); voxels behind a camera or outside its image get 0.

use crate::volume::cameras::CameraTensors;
use crate::volume::project::project_points;
use tch::Tensor;

/// A normalized coordinate whose bilinear footprint lies wholly outside any image.
const OUTSIDE: f64 = 3.0;

/// Where the voxel centres of a cube fall in every view.
#[derive(Debug)]
pub struct VoxelGrid {
    /// `[S, V, B^3, 2]` normalized image coordinates of the voxel centres.
    pub normalized: Tensor,
    /// `[S, V, B^3]` 1 where the view sees the voxel (in front, inside the image), else 0.
    pub mask: Tensor,
    /// `[S, V, B^3, 2]` the sampling grid: `normalized` where seen, else a point far outside
    /// the image, so `grid_sample` with zero padding returns exactly 0 there (no mask pass).
    sampling: Tensor,
    /// Voxels per side B.
    pub side: usize,
}

impl VoxelGrid {
    /// Projects the `side`^3 voxel centres of each sample's cube into its views (no
    /// autograd).
    pub fn new(cams: &CameraTensors, side: usize) -> Self {
        let _guard = tch::no_grad_guard();
        let projection = project_points(&cams.voxel_centres(side), cams);
        let normalized = projection.normalized;
        let inside = normalized.abs().le(1.0).all_dim(-1, false);
        let mask = projection
            .valid
            .logical_and(&inside)
            .to_kind(normalized.kind());
        let outside = Tensor::full_like(&normalized, OUTSIDE);
        let sampling = normalized.where_self(&mask.unsqueeze(-1).gt(0.5), &outside);
        VoxelGrid {
            normalized,
            mask,
            sampling,
            side,
        }
    }
}

/// Samples heatmaps `[N, V, C, h, w]` at the voxel centres of a grid of S = 1 or S = N
/// samples: `[N, V, C, B, B, B]`.
pub fn unproject(heatmaps: &Tensor, grid: &VoxelGrid) -> Tensor {
    let size = heatmaps.size();
    let (n, v, c) = (size[0], size[1], size[2]);
    let b = grid.side as i64;
    let voxels = b * b * b;
    let sampling = grid
        .sampling
        .expand([n, v, voxels, 2], false)
        .reshape([n * v, 1, voxels, 2]);
    heatmaps
        .reshape([n * v, c, size[3], size[4]])
        .grid_sampler(&sampling, 0, 0, false)
        .view([n, v, c, b, b, b])
}

/// Softmax aggregation over views (dim 1): `sum_i softmax_i(V_i) * V_i`,
/// `[N, V, C, B, B, B]` -> `[N, C, B, B, B]`, over the views `present` `[N, V]` (1.0 / 0.0,
/// [`crate::volume::presence::views_present`]; `None`: all) marks: a view left out has no
/// weight in the softmax and adds nothing.
pub fn aggregate_views(volumes: &Tensor, present: Option<&Tensor>) -> Tensor {
    let kind = volumes.kind();
    let weights = match present {
        None => volumes.softmax(1, kind),
        Some(present) => {
            let s = present.size();
            let leave_out = present.view([s[0], s[1], 1, 1, 1, 1]).log();
            (volumes + leave_out).softmax(1, kind)
        }
    };
    (weights * volumes).sum_dim_intlist(1, false, kind)
}
