//! Drawing over camera frames: discs and segments at already-projected pixel coordinates
//! (OpenCV convention, pixel centres at integers), nearest-neighbour enlargement of small
//! frames, and the side-by-side strip of every view of one frame set.

use geometry::pixel::rescale_pixel;
use image::{Rgb, RgbImage};

/// Colour of the ground-truth joints.
pub const TRUTH_COLOUR: [u8; 3] = [255, 255, 255];
/// Colour of the discovered skeleton's edges.
pub const EDGE_COLOUR: [u8; 3] = [255, 230, 90];

/// Fills the pixels whose centres lie within `radius` of `centre` (pixels, `[u, v]`).
/// Points outside the image, or not finite, draw nothing.
pub fn draw_disc(image: &mut RgbImage, centre: [f64; 2], radius: f64, colour: [u8; 3]) {
    draw_where(image, centre, centre, radius, |d| d <= radius, colour);
}

/// Draws a ring: the pixels whose centres lie between `radius - width` and `radius` from
/// `centre`.
pub fn draw_ring(image: &mut RgbImage, centre: [f64; 2], radius: f64, width: f64, colour: [u8; 3]) {
    draw_where(
        image,
        centre,
        centre,
        radius,
        |d| d <= radius && d > radius - width,
        colour,
    );
}

/// Fills the pixels whose centres lie within `width / 2` of the segment from `a` to `b`.
pub fn draw_segment(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], width: f64, colour: [u8; 3]) {
    let half = width / 2.0;
    draw_where(image, a, b, half, |d| d <= half, colour);
}

/// Sets the pixels of the bounding box of segment `a`-`b` grown by `margin` whose distance
/// to the segment passes `inside`.
fn draw_where(
    image: &mut RgbImage,
    a: [f64; 2],
    b: [f64; 2],
    margin: f64,
    inside: impl Fn(f64) -> bool,
    colour: [u8; 3],
) {
    if !(a.iter().chain(&b).all(|c| c.is_finite()) && margin.is_finite()) {
        return;
    }
    let (w, h) = (image.width() as f64, image.height() as f64);
    let lo_u = (a[0].min(b[0]) - margin).floor().max(0.0);
    let hi_u = (a[0].max(b[0]) + margin).ceil().min(w - 1.0);
    let lo_v = (a[1].min(b[1]) - margin).floor().max(0.0);
    let hi_v = (a[1].max(b[1]) + margin).ceil().min(h - 1.0);
    if lo_u > hi_u || lo_v > hi_v {
        return;
    }
    for v in lo_v as u32..=hi_v as u32 {
        for u in lo_u as u32..=hi_u as u32 {
            if inside(distance_to_segment([u as f64, v as f64], a, b)) {
                image.put_pixel(u, v, Rgb(colour));
            }
        }
    }
}

fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let s = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - s * dx).powi(2) + (p[1] - a[1] - s * dy).powi(2)).sqrt()
}

/// Enlarges `image` by the integer `factor` (nearest neighbour).
pub fn enlarge(image: &RgbImage, factor: u32) -> RgbImage {
    let factor = factor.max(1);
    RgbImage::from_fn(image.width() * factor, image.height() * factor, |x, y| {
        *image.get_pixel(x / factor, y / factor)
    })
}

/// One camera's frame with the keypoints and joints projected into it (pixels of `frame`;
/// `None` for a point behind the camera or missing).
#[derive(Clone, Debug)]
pub struct ViewOverlay {
    /// Camera name.
    pub camera: String,
    /// The frame as recorded.
    pub frame: RgbImage,
    /// Discovered keypoints, `[K]`.
    pub keypoints: Vec<Option<[f64; 2]>>,
    /// Ground-truth joints, `[J]`.
    pub truth: Vec<Option<[f64; 2]>>,
}

/// Draws one view enlarged by `factor`: the skeleton's `edges` (`[E]` keypoint pairs with
/// weights in (0, 1] scaling their width), the true joints as white rings, the keypoints as
/// discs in `palette` colours.
pub fn draw_view(
    view: &ViewOverlay,
    edges: &[([usize; 2], f64)],
    palette: &[[u8; 3]],
    factor: u32,
) -> RgbImage {
    let mut image = enlarge(&view.frame, factor);
    let (w, h) = (view.frame.width(), view.frame.height());
    let scale = |p: [f64; 2]| {
        [
            rescale_pixel(p[0], w, w * factor),
            rescale_pixel(p[1], h, h * factor),
        ]
    };
    let unit = (factor as f64).max(2.0);
    for &([a, b], weight) in edges {
        if let (Some(Some(pa)), Some(Some(pb))) = (view.keypoints.get(a), view.keypoints.get(b)) {
            let width = (0.35 + 0.65 * weight.clamp(0.0, 1.0)) * unit;
            draw_segment(&mut image, scale(*pa), scale(*pb), width, EDGE_COLOUR);
        }
    }
    for p in view.truth.iter().flatten() {
        draw_ring(&mut image, scale(*p), 1.6 * unit, 0.6 * unit, TRUTH_COLOUR);
    }
    for (k, p) in view.keypoints.iter().enumerate() {
        if let Some(p) = p {
            draw_disc(
                &mut image,
                scale(*p),
                1.4 * unit,
                palette[k % palette.len()],
            );
        }
    }
    image
}

/// Puts `images` side by side, `gap` pixels apart on a white background, tops aligned.
pub fn side_by_side(images: &[RgbImage], gap: u32) -> RgbImage {
    let width = images.iter().map(RgbImage::width).sum::<u32>()
        + gap * images.len().saturating_sub(1) as u32;
    let height = images.iter().map(RgbImage::height).max().unwrap_or(0);
    let mut strip = RgbImage::from_pixel(width.max(1), height.max(1), Rgb([255, 255, 255]));
    let mut x = 0;
    for image in images {
        image::imageops::replace(&mut strip, image, x as i64, 0);
        x += image.width() + gap;
    }
    strip
}
