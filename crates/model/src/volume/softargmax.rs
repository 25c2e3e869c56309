//! 3D soft-argmax: per keypoint channel a softmax over all B^3 voxels, then the expected
//! voxel centre. The logits are multiplied by a fixed `multiplier` first (the authors scale
//! the volume the same way; 1 keeps the raw V2V output).

use tch::Tensor;

/// Soft-argmax of the volumes.
pub struct SoftArgmax {
    /// `[N, J, 3]` expected positions (world units).
    pub points: Tensor,
    /// `[N, J]` largest voxel probability per channel (a confidence in (0, 1]).
    pub peak: Tensor,
}

/// `volumes` `[N, J, B, B, B]`, `centres` `[S, B^3, 3]` with S = 1 or N (see
/// `CameraTensors::voxel_centres`).
pub fn soft_argmax(volumes: &Tensor, centres: &Tensor, multiplier: f64) -> SoftArgmax {
    let (n, j) = (volumes.size()[0], volumes.size()[1]);
    let probabilities = (volumes.view([n, j, -1]) * multiplier).softmax(-1, volumes.kind());
    SoftArgmax {
        points: probabilities.matmul(centres),
        peak: probabilities.detach().amax(-1, false),
    }
}
