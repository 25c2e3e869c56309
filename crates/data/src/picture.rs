//! Views for people: a view at a readable size with its camera resized to match, views laid
//! side by side on a dark sheet, and the wireframe of a cube projected through the full camera
//! model. The shapes themselves are the `draw` crate's.

use crate::resample::{downscale, work_dimensions};
use draw::{enlarge, segment, Ink, Layout};
use geometry::Camera;
use image::RgbImage;
use nalgebra::Point3;

/// How views are laid side by side: 4 pixels apart and around, on a dark background.
pub const PANELS: Layout = Layout {
    gap: 4,
    border: 4,
    background: [24, 24, 24],
};

/// Views are shown with their longest side at most this many pixels.
const LARGEST: u32 = 640;
/// Views this small or smaller are enlarged twice.
const SMALL: u32 = 200;
/// Samples along each cube edge (edges bend under lens distortion).
const EDGE_SAMPLES: usize = 24;

/// A view prepared for drawing: views up to 200 pixels enlarged twice (nearest neighbour),
/// views over 640 reduced, and `camera` resized to match (so world points project onto the
/// shown image).
pub fn view_panel(image: &RgbImage, camera: &Camera) -> (RgbImage, Camera) {
    let (w, h) = image.dimensions();
    if w.max(h) <= SMALL {
        let panel = enlarge(image, 2);
        let (pw, ph) = panel.dimensions();
        (panel, camera.resized(pw, ph))
    } else {
        let (dw, dh) = work_dimensions(w, h, LARGEST);
        (downscale(image, dw, dh), camera.resized(dw, dh))
    }
}

/// The 8 corners of the axis-aligned cube (`centre`, `side`), corner `i` at `centre +
/// side / 2 * (+-1, +-1, +-1)` with bit 0, 1, 2 of `i` choosing + for x, y, z.
pub fn cube_corners(centre: [f64; 3], side: f64) -> [[f64; 3]; 8] {
    std::array::from_fn(|i| {
        let sign = |bit: usize| if i & bit == 0 { -0.5 } else { 0.5 };
        [
            centre[0] + side * sign(1),
            centre[1] + side * sign(2),
            centre[2] + side * sign(4),
        ]
    })
}

/// The 12 edges of a cube as pairs of [`cube_corners`] indices (corners differing in one bit).
pub fn cube_edges() -> Vec<(usize, usize)> {
    (0..8)
        .flat_map(|a| [1, 2, 4].map(move |bit| (a, a | bit)))
        .filter(|(a, b)| a != b)
        .collect()
}

/// The pixel of world point `p` in `camera` (full model with distortion), `None` behind it.
pub fn pixel_of(camera: &Camera, p: [f64; 3]) -> Option<[f64; 2]> {
    camera
        .project(&Point3::from(p))
        .map(|q| [q.x, q.y])
        .filter(|q| q[0].is_finite() && q[1].is_finite())
}

/// Draws the cube (`centre`, `side`) through `camera`: each edge sampled along its length and
/// projected, so that it bends as the lens bends it; pieces behind the camera are skipped.
pub fn draw_cube(
    image: &mut RgbImage,
    camera: &Camera,
    centre: [f64; 3],
    side: f64,
    colour: [u8; 3],
) {
    if !(side.is_finite() && side > 0.0) {
        return;
    }
    let corners = cube_corners(centre, side);
    for (a, b) in cube_edges() {
        let at = |t: f64| -> [f64; 3] {
            std::array::from_fn(|k| corners[a][k] + t * (corners[b][k] - corners[a][k]))
        };
        let mut last = pixel_of(camera, at(0.0));
        for s in 1..=EDGE_SAMPLES {
            let next = pixel_of(camera, at(s as f64 / EDGE_SAMPLES as f64));
            if let (Some(p), Some(q)) = (last, next) {
                segment(image, p, q, 2.0, Ink::stepped(colour));
            }
            last = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_has_twelve_edges_between_corners_one_side_apart() {
        let corners = cube_corners([1.0, 2.0, 3.0], 2.0);
        assert_eq!(corners[0], [0.0, 1.0, 2.0]);
        assert_eq!(corners[7], [2.0, 3.0, 4.0]);
        let edges = cube_edges();
        assert_eq!(edges.len(), 12);
        for (a, b) in edges {
            let d: f64 = (0..3)
                .map(|k| (corners[a][k] - corners[b][k]).powi(2))
                .sum();
            assert!((d - 4.0).abs() < 1e-12);
        }
    }
}
