//! The one conversion between pixel and normalized image coordinates used by the whole project.
//!
//! Pixels follow OpenCV: the centre of the top-left pixel is (0, 0), so an image of width W
//! spans [-0.5, W - 0.5]. Normalized coordinates follow PyTorch's `grid_sample` /
//! `interpolate` with `align_corners = false`: -1 and +1 are the outer edges of the image,
//! so pixel centre u maps to (2u + 1) / W - 1. Heatmap unprojection, keypoint projection
//! and edge rendering all go through these two functions.

/// Pixel coordinate `u` (OpenCV convention) in an image `extent` pixels wide -> [-1, 1].
pub fn pixel_to_normalized(u: f64, extent: u32) -> f64 {
    (2.0 * u + 1.0) / extent as f64 - 1.0
}

/// Normalized coordinate `n` in [-1, 1] -> pixel coordinate in an image `extent` pixels wide.
pub fn normalized_to_pixel(n: f64, extent: u32) -> f64 {
    ((n + 1.0) * extent as f64 - 1.0) / 2.0
}

/// Maps a pixel coordinate in an image of `from` pixels to the same scene point in the
/// image resampled to `to` pixels (half-pixel-centre resampling, as OpenCV `resize` and
/// PyTorch `interpolate(align_corners = false)` do).
pub fn rescale_pixel(u: f64, from: u32, to: u32) -> f64 {
    (u + 0.5) * (to as f64 / from as f64) - 0.5
}

/// True when pixel `(u, v)` falls on an image of `size` `[width, height]`: the half-open
/// span `[-0.5, W - 0.5) x [-0.5, H - 0.5)` that the image's pixels cover (so the right and
/// bottom edges belong to the next image of a tiling, never to two).
pub fn inside_image(u: f64, v: f64, size: [u32; 2]) -> bool {
    (-0.5..size[0] as f64 - 0.5).contains(&u) && (-0.5..size[1] as f64 - 0.5).contains(&v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_edges_and_centres_have_known_values() {
        assert_eq!(pixel_to_normalized(-0.5, 64), -1.0);
        assert_eq!(pixel_to_normalized(63.5, 64), 1.0);
        assert_eq!(pixel_to_normalized(0.0, 4), -0.75);
        assert_eq!(pixel_to_normalized(1.5, 4), 0.0);
        assert_eq!(normalized_to_pixel(0.75, 4), 3.0);
    }

    #[test]
    fn the_image_is_half_open() {
        assert!(inside_image(-0.5, -0.5, [4, 3]));
        assert!(inside_image(3.49, 2.49, [4, 3]));
        assert!(!inside_image(3.5, 0.0, [4, 3]));
        assert!(!inside_image(0.0, 2.5, [4, 3]));
        assert!(!inside_image(f64::NAN, 0.0, [4, 3]));
    }

    #[test]
    fn conversions_are_inverse() {
        for &u in &[-0.5, 0.0, 3.25, 99.0, 127.5] {
            let n = pixel_to_normalized(u, 128);
            assert!((normalized_to_pixel(n, 128) - u).abs() < 1e-12);
        }
    }

    #[test]
    fn rescaling_keeps_normalized_coordinate() {
        for &u in &[0.0, 10.3, 255.0] {
            let v = rescale_pixel(u, 256, 64);
            assert!((pixel_to_normalized(u, 256) - pixel_to_normalized(v, 64)).abs() < 1e-12);
        }
        assert_eq!(rescale_pixel(1.5, 4, 2), 0.5);
    }
}
