//! One labelled frame: the frame enlarged for legibility, the keypoints projected through
//! the camera (lens distortion included) and drawn over it with the skeleton.

use super::marks::{draw_labels, keypoint_colour, Mark};
use super::plan::Plan;
use crate::page::overlay::EDGE_COLOUR;
use draw::enlarge;
use geometry::nalgebra::Point3;
use geometry::pixel::rescale_pixel;
use geometry::Camera;
use image::RgbImage;

/// The integer enlargement that brings `width` to at least `min_width`.
pub(super) fn enlargement(width: u32, min_width: u32) -> u32 {
    min_width.div_ceil(width.max(1)).max(1)
}

/// Disc radius for a picture whose shorter side is `side` pixels.
pub(super) fn radius_for(side: u32) -> f64 {
    (side as f64 / 100.0).max(3.0)
}

/// Pixel of `point` in `camera`'s frame enlarged `factor` times; `None` behind the camera,
/// not finite, or far outside the picture (where lens distortion folds back).
pub(super) fn pixel_of(camera: &Camera, point: &[f64; 3], factor: u32) -> Option<[f64; 2]> {
    if !point.iter().all(|c| c.is_finite()) {
        return None;
    }
    let pixel = camera.project(&Point3::from(*point))?;
    let [w, h] = camera.size.map(f64::from);
    let inside = (-w..2.0 * w).contains(&pixel.x) && (-h..2.0 * h).contains(&pixel.y);
    (inside && pixel.x.is_finite() && pixel.y.is_finite()).then(|| {
        [
            rescale_pixel(pixel.x, camera.size[0], camera.size[0] * factor),
            rescale_pixel(pixel.y, camera.size[1], camera.size[1] * factor),
        ]
    })
}

/// The marks of the keypoints of row `row` (`None`: no keypoints at this frame).
pub(super) fn marks(
    plan: &Plan,
    row: usize,
    at: impl Fn(&[f64; 3]) -> Option<[f64; 2]>,
) -> Vec<Mark> {
    let j = plan.keypoints.poses.num_joints();
    plan.keypoints
        .poses
        .pose(row)
        .iter()
        .enumerate()
        .map(|(k, p)| Mark {
            at: at(p),
            colour: keypoint_colour(k),
            opacity: plan.opacities[row * j + k],
        })
        .collect()
}

/// `frame` enlarged `factor` times with the keypoints `marks` (pixels of the enlarged frame)
/// and the skeleton's `edges` drawn over it, discs sized by the picture.
pub fn label_frame(
    frame: &RgbImage,
    factor: u32,
    marks: &[Mark],
    edges: &[([usize; 2], f64)],
) -> RgbImage {
    let mut image = if factor > 1 {
        enlarge(frame, factor)
    } else {
        frame.clone()
    };
    let radius = radius_for(image.width().min(image.height()));
    draw_labels(&mut image, marks, edges, radius, EDGE_COLOUR);
    image
}
