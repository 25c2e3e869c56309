//! Differentiable multi-view geometry on tensors: the rig as camera tensors, projection of
//! world points into every view, unprojection of heatmaps into the voxel cube with
//! aggregation over the views that carry the subject, the 3D soft-argmax, the baselines' 2D
//! soft-argmax, DLT and depth maps, and the drawing of projected keypoints as edge maps.

pub mod cameras;
pub mod correction;
pub mod depth;
pub mod edges;
pub mod presence;
pub mod project;
pub mod softargmax;
pub mod triangulate;
pub mod unproject;
