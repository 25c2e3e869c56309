//! Which views of a frame set carry the subject: a view whose image is blank (a camera that
//! dropped frames: black, grey or any other uniform picture) or that sees none of the cube
//! is left out of that frame set's volume, its triangulation or depth average, its drawn
//! keypoints and its reconstruction terms, instead of feeding them noise.
//!
//! Both tests are label-free and read only the network's own inputs: the spread of the image
//! and where the cube falls. A view in which the subject is hidden behind something is not
//! found by either (no label-free test tells it from a subject that is simply still), and a
//! covered lens with sensor noise is not uniform enough to be called blank.

use crate::volume::cameras::CameraTensors;
use crate::volume::unproject::VoxelGrid;
use tch::{Kind, Tensor};

/// A view's image is blank when the standard deviation of its values (all channels, in
/// [0, 1]) is below this: half an 8-bit grey level. Real images of a scene spread over tens
/// of levels; a dropped frame over none.
pub const BLANK_STD: f64 = 0.5 / 255.0;

/// Cube points per side projected to tell whether a view sees any of the cube.
const CUBE_POINTS_PER_SIDE: usize = 4;

/// `[M, V]` 1.0 where the view of frames `[M, V, 3, H, W]` carries the subject (its image is
/// not blank and it sees some of its sample's cube in `cams`, 1 or M samples), 0.0 where it
/// does not; `None` when every view of every frame set does (the common case, which then
/// runs exactly as if no view were ever left out). A frame set in which no view passes keeps
/// all of them: the network has nothing better to look at, and its loss terms are few.
pub fn views_present(frames: &Tensor, cams: &CameraTensors) -> Option<Tensor> {
    let _guard = tch::no_grad_guard();
    let size = frames.size();
    let (m, v) = (size[0], size[1]);
    let lit = frames
        .view([m, v, -1])
        .to_kind(Kind::Float)
        .std_dim(-1, false, false)
        .gt(BLANK_STD);
    let grid = VoxelGrid::new(cams, CUBE_POINTS_PER_SIDE);
    let seen = grid.mask.gt(0.5).any_dim(-1, false).expand([m, v], false);
    let present = lit.logical_and(&seen);
    let none = present.any_dim(1, true).logical_not();
    let present = present.logical_or(&none);
    if present.all().int64_value(&[]) == 1 {
        None
    } else {
        Some(present.to_kind(frames.kind()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::nalgebra::{Point3, Vector3};
    use geometry::{intrinsics, Camera, Rig};

    /// A camera of 128 x 128 pixels (a 60-degree view) at `position`, looking at `target`.
    fn camera(name: &str, position: Point3<f64>, target: Point3<f64>) -> Camera {
        let k = intrinsics(110.0, 110.0, 63.5, 63.5);
        Camera::look_at(name, [128, 128], k, position, target, Vector3::z())
    }

    /// Three cameras on a circle of 900 around the origin, 600 up, looking at the origin.
    fn ring() -> Vec<Camera> {
        (0..3)
            .map(|i| {
                let angle = i as f64 * std::f64::consts::TAU / 3.0;
                let position = Point3::new(900.0 * angle.cos(), 900.0 * angle.sin(), 600.0);
                camera(&format!("cam_{i}"), position, Point3::origin())
            })
            .collect()
    }

    fn present_of(frames: &Tensor, cams: &CameraTensors) -> Option<Vec<f64>> {
        views_present(frames, cams)
            .map(|p| Vec::<f64>::try_from(p.view([-1]).to_kind(Kind::Double)).unwrap())
    }

    #[test]
    fn blank_views_are_left_out_of_their_frame_set() {
        let rig = Rig::new(ring()).unwrap();
        let cams = CameraTensors::from_rig(&rig, 16, [0.0; 3], 300.0, tch::Device::Cpu).unwrap();
        let frames = Tensor::rand([2, 3, 3, 16, 16], (Kind::Float, tch::Device::Cpu));
        assert_eq!(present_of(&frames, &cams), None);
        let blanked = frames.copy();
        let _ = blanked.get(1).get(2).fill_(0.0);
        let _ = blanked.get(0).get(0).fill_(0.7);
        // A nearly uniform picture (a tenth of a grey level of noise) is blank too.
        blanked
            .get(0)
            .get(1)
            .copy_(&(frames.get(0).get(1) * (0.1 / 255.0) + 0.3));
        assert_eq!(
            present_of(&blanked, &cams),
            Some(vec![0.0, 0.0, 1.0, 1.0, 1.0, 0.0])
        );
        // Every view of a frame set blank: all of its views are kept.
        let dark = frames.copy();
        let _ = dark.get(0).fill_(0.0);
        assert_eq!(present_of(&dark, &cams), None);
    }

    #[test]
    fn a_view_that_sees_none_of_the_cube_is_left_out() {
        let mut cameras = ring();
        let position = Point3::new(900.0, 0.0, 600.0);
        cameras[0] = camera("cam_0", position, Point3::new(1800.0, 0.0, 600.0));
        let rig = Rig::new(cameras).unwrap();
        let cams = CameraTensors::from_rig(&rig, 16, [0.0; 3], 300.0, tch::Device::Cpu).unwrap();
        let frames = Tensor::rand([1, 3, 3, 16, 16], (Kind::Float, tch::Device::Cpu));
        assert_eq!(present_of(&frames, &cams), Some(vec![0.0, 1.0, 1.0]));
    }
}
