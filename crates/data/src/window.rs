//! Square windows around a cube in each view: where a subject-centred volume is seen. The
//! window is the square around the projections of the cube's corners (plus a margin), in the
//! view's pixels; it may reach past the image, whose missing pixels are black. Cutting a frame
//! to its window and resizing it to the network input, with the camera cropped and resized the
//! same way, keeps every projection consistent (the geometry crate's one convention).

use crate::picture::{cube_corners, pixel_of};
use geometry::Camera;
use image::RgbImage;

/// Extra border around the projected corners, as a fraction of the window side.
const MARGIN: f64 = 0.05;
/// Windows are never smaller than this many pixels a side.
const SMALLEST: u32 = 8;
/// Nor larger than this many times the image's longer side (a cube around the camera).
const LARGEST_FACTOR: u32 = 4;

/// A square window of a view: its top-left pixel (`x0`, `y0`) in the view's pixels and its
/// side, pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// Column of the window's left pixel (may be negative).
    pub x0: i64,
    /// Row of the window's top pixel (may be negative).
    pub y0: i64,
    /// Side, pixels.
    pub side: u32,
}

impl Window {
    /// The window of `camera` around the cube (`centre`, `side`, world units): `None` when
    /// every corner of the cube is behind the camera.
    pub fn around(camera: &Camera, centre: [f64; 3], side: f64) -> Option<Window> {
        let pixels: Vec<[f64; 2]> = cube_corners(centre, side)
            .iter()
            .filter_map(|&corner| pixel_of(camera, corner))
            .collect();
        if pixels.is_empty() {
            return None;
        }
        let (mut low, mut high) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &pixels {
            for k in 0..2 {
                low[k] = low[k].min(p[k]);
                high[k] = high[k].max(p[k]);
            }
        }
        let largest = LARGEST_FACTOR * camera.size[0].max(camera.size[1]);
        let extent = (high[0] - low[0]).max(high[1] - low[1]) * (1.0 + 2.0 * MARGIN);
        let side = (extent.ceil() as u32).clamp(SMALLEST, largest);
        let centre = [0.5 * (low[0] + high[0]), 0.5 * (low[1] + high[1])];
        // Pixel centres are at integer coordinates: the window's pixels x0 .. x0 + side - 1
        // are centred on `centre`.
        let start = |c: f64| (c - (side as f64 - 1.0) / 2.0).round() as i64;
        Some(Window {
            x0: start(centre[0]),
            y0: start(centre[1]),
            side,
        })
    }

    /// The camera of the window (`camera` cropped to it).
    pub fn camera(&self, camera: &Camera) -> Camera {
        camera.cropped(self.x0, self.y0, self.side, self.side)
    }

    /// The window cut out of `image`, black where it reaches past the image.
    pub fn cut(&self, image: &RgbImage) -> RgbImage {
        let mut out = RgbImage::new(self.side, self.side);
        image::imageops::replace(&mut out, image, -self.x0, -self.y0);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::intrinsics;
    use nalgebra::{Point3, Vector3};

    fn camera() -> Camera {
        Camera::look_at(
            "cam",
            [320, 240],
            intrinsics(300.0, 300.0, 159.5, 119.5),
            Point3::new(0.0, -2000.0, 800.0),
            Point3::new(0.0, 0.0, 100.0),
            Vector3::z(),
        )
    }

    #[test]
    fn the_window_holds_every_corner_and_a_point_keeps_its_place() {
        let camera = camera();
        let (centre, side) = ([150.0, 80.0, 120.0], 300.0);
        let window = Window::around(&camera, centre, side).unwrap();
        let cropped = window.camera(&camera);
        for corner in cube_corners(centre, side) {
            let p = pixel_of(&cropped, corner).unwrap();
            assert!(
                p.iter()
                    .all(|&v| (-0.5..window.side as f64 - 0.5).contains(&v)),
                "{p:?} outside the {}-pixel window",
                window.side
            );
        }
        // A point lands in the window where it lands in the frame, moved by the window's
        // offset; in the resized window where the rescaled pixel says.
        let point = [120.0, 60.0, 150.0];
        let full = pixel_of(&camera, point).unwrap();
        let inside = pixel_of(&cropped, point).unwrap();
        assert!((inside[0] - (full[0] - window.x0 as f64)).abs() < 1e-9);
        assert!((inside[1] - (full[1] - window.y0 as f64)).abs() < 1e-9);
        let small = pixel_of(&cropped.resized(64, 64), point).unwrap();
        let expected = geometry::pixel::rescale_pixel(inside[0], window.side, 64);
        assert!((small[0] - expected).abs() < 1e-9);
    }

    #[test]
    fn cutting_past_the_edge_pads_black_and_keeps_pixels_in_place() {
        let image = RgbImage::from_fn(10, 8, |x, y| image::Rgb([x as u8, y as u8, 200]));
        let window = Window {
            x0: -3,
            y0: 5,
            side: 6,
        };
        let cut = window.cut(&image);
        assert_eq!(cut.dimensions(), (6, 6));
        assert_eq!(cut.get_pixel(0, 0), &image::Rgb([0, 0, 0]));
        // Window pixel (3, 0) is image pixel (0, 5).
        assert_eq!(cut.get_pixel(3, 0), &image::Rgb([0, 5, 200]));
        assert_eq!(cut.get_pixel(5, 2), &image::Rgb([2, 7, 200]));
        assert_eq!(cut.get_pixel(5, 3), &image::Rgb([0, 0, 0]));
    }

    #[test]
    fn a_cube_behind_the_camera_has_no_window() {
        assert!(Window::around(&camera(), [0.0, -5000.0, 800.0], 100.0).is_none());
    }
}
