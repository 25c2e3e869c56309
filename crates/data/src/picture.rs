//! Pictures for people, the one set of drawing helpers of the data crate: views laid side by
//! side at a readable size with their cameras resized to match, lines, discs, the wireframe of
//! a cube projected through the full camera model, and atomic PNG output.

use crate::error::DataError;
use crate::resample::{downscale, work_dimensions};
use geometry::Camera;
use image::{Rgb, RgbImage};
use nalgebra::Point3;
use std::path::Path;

/// Gap between panels, pixels.
const GAP: u32 = 4;
/// Views are shown with their longest side at most this many pixels.
const LARGEST: u32 = 640;
/// Views this small or smaller are enlarged twice.
const SMALL: u32 = 200;
/// Samples along each cube edge (edges bend under lens distortion).
const EDGE_SAMPLES: usize = 24;

/// A view prepared for drawing: views up to 200 pixels enlarged twice, views over 640
/// reduced, and `camera` resized to match (so world points project onto the shown image).
pub fn view_panel(image: &RgbImage, camera: &Camera) -> (RgbImage, Camera) {
    let (w, h) = image.dimensions();
    if w.max(h) <= SMALL {
        let panel = enlarge(image);
        let (pw, ph) = panel.dimensions();
        (panel, camera.resized(pw, ph))
    } else {
        let (dw, dh) = work_dimensions(w, h, LARGEST);
        (downscale(image, dw, dh), camera.resized(dw, dh))
    }
}

/// `image` enlarged twice (nearest neighbour: source pixel `i` covers `2i` and `2i + 1`,
/// whose centre `2i + 0.5` is where `rescale_pixel` puts it).
pub fn enlarge(image: &RgbImage) -> RgbImage {
    let (w, h) = image.dimensions();
    RgbImage::from_fn(w * 2, h * 2, |x, y| *image.get_pixel(x / 2, y / 2))
}

/// `panels` side by side on a dark background, top-aligned.
pub fn side_by_side(panels: &[RgbImage]) -> RgbImage {
    let width = panels.iter().map(|p| p.width() + GAP).sum::<u32>() + GAP;
    let height = panels.iter().map(RgbImage::height).max().unwrap_or(1) + 2 * GAP;
    let mut sheet = RgbImage::from_pixel(width, height, Rgb([24, 24, 24]));
    let mut x0 = GAP;
    for panel in panels {
        image::imageops::replace(&mut sheet, panel, i64::from(x0), i64::from(GAP));
        x0 += panel.width() + GAP;
    }
    sheet
}

/// Sets one pixel when it lies inside the image.
pub fn put(image: &mut RgbImage, x: i64, y: i64, colour: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, colour);
    }
}

/// A line from `a` to `b` (pixel coordinates) `width` pixels wide (1 or 2; very long lines are
/// drawn in at most 20,000 steps).
pub fn draw_line(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], width: u32, colour: Rgb<u8>) {
    let span = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
    if !span.is_finite() {
        return;
    }
    let steps = (span.ceil() as usize).clamp(1, 20_000);
    let offsets: &[(i64, i64)] = if width >= 2 {
        &[(0, 0), (1, 0), (0, 1), (1, 1)]
    } else {
        &[(0, 0)]
    };
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
        let (x, y) = if width >= 2 {
            (x.floor() as i64, y.floor() as i64)
        } else {
            (x.round() as i64, y.round() as i64)
        };
        for (dx, dy) in offsets {
            put(image, x + dx, y + dy, colour);
        }
    }
}

/// A filled disc of `radius` pixels centred on `c`.
pub fn draw_disc(image: &mut RgbImage, c: [f64; 2], radius: f64, colour: Rgb<u8>) {
    if !(c[0].is_finite() && c[1].is_finite()) {
        return;
    }
    let r = radius.ceil() as i64;
    let (cx, cy) = (c[0].round() as i64, c[1].round() as i64);
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (cx + dx, cy + dy);
            if (x as f64 - c[0]).powi(2) + (y as f64 - c[1]).powi(2) <= radius * radius {
                put(image, x, y, colour);
            }
        }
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
    colour: Rgb<u8>,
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
                draw_line(image, p, q, 2, colour);
            }
            last = next;
        }
    }
}

/// Writes `image` as PNG to `path` atomically.
pub fn save_png(image: &RgbImage, path: &Path) -> Result<(), DataError> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| DataError::io(path, std::io::Error::other(e.to_string())))?;
    files::write_atomic(path, &bytes)?;
    Ok(())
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

    #[test]
    fn lines_and_discs_touch_the_expected_pixels() {
        let mut image = RgbImage::new(8, 8);
        let white = Rgb([255; 3]);
        draw_line(&mut image, [1.0, 1.0], [5.0, 1.0], 1, white);
        assert!((1..=5).all(|x| image.get_pixel(x, 1) == &white));
        assert_eq!(image.get_pixel(6, 1), &Rgb([0; 3]));
        draw_disc(&mut image, [4.0, 5.0], 1.0, white);
        assert_eq!(image.get_pixel(4, 6), &white);
        assert_eq!(image.get_pixel(5, 6), &Rgb([0; 3]));
        // Off the image: nothing drawn, no panic.
        draw_line(&mut image, [-50.0, -50.0], [-40.0, f64::NAN], 2, white);
    }
}
