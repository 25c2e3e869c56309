//! Drawing labels over a frame: antialiased, alpha-blended discs and segments at pixel
//! coordinates (OpenCV convention, pixel centres at integers), the colour of every keypoint
//! and the opacity its confidence gives it.

use crate::page::plots::PALETTE;
use image::{Rgb, RgbImage};

/// Tableau 20's light colours, for keypoints 10 to 19 (0 to 9 take the report's
/// [`PALETTE`], so that a keypoint has the same colour on the report page and in the videos).
const LIGHT: [[u8; 3]; 10] = [
    [174, 199, 232],
    [255, 187, 120],
    [152, 223, 138],
    [255, 152, 150],
    [197, 176, 213],
    [196, 156, 148],
    [247, 182, 210],
    [199, 199, 199],
    [219, 219, 141],
    [158, 218, 229],
];

/// The fixed colour of keypoint `k`: the report's palette for the first 10, Tableau 20's
/// light colours for the next 10, then hues a golden angle apart.
///
/// ```
/// use report::label::draw::keypoint_colour;
/// assert_eq!(keypoint_colour(0), report::page::plots::PALETTE[0]);
/// assert_ne!(keypoint_colour(3), keypoint_colour(13));
/// assert_ne!(keypoint_colour(20), keypoint_colour(21));
/// ```
pub fn keypoint_colour(k: usize) -> [u8; 3] {
    match k {
        0..=9 => PALETTE[k],
        10..=19 => LIGHT[k - 10],
        _ => {
            let hue = ((k - 20) as f64 * 137.507_764) % 360.0;
            hsv(hue, 0.75, 0.95)
        }
    }
}

/// An RGB colour from hue (degrees), saturation and value in [0, 1].
fn hsv(hue: f64, saturation: f64, value: f64) -> [u8; 3] {
    let c = value * saturation;
    let h = hue / 60.0;
    let x = c * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = value - c;
    [r, g, b].map(|v| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

/// The opacity of a keypoint of confidence `confidence` when `reference` is the confidence
/// drawn fully opaque: 1 at or above `reference`, falling linearly to `faded` at half of it and
/// below. A NaN confidence (unknown) or a reference that is not a positive number draws opaque.
///
/// ```
/// use report::label::draw::opacity;
/// assert_eq!(opacity(0.2, 0.1, 0.25), 1.0);
/// assert_eq!(opacity(0.05, 0.1, 0.25), 0.25);
/// assert!((opacity(0.075, 0.1, 0.25) - 0.625).abs() < 1e-12);
/// assert_eq!(opacity(f64::NAN, 0.1, 0.25), 1.0);
/// ```
pub fn opacity(confidence: f64, reference: f64, faded: f64) -> f64 {
    if !(confidence.is_finite() && reference.is_finite() && reference > 0.0) {
        return 1.0;
    }
    let t = ((confidence / reference - 0.5) / 0.5).clamp(0.0, 1.0);
    faded + (1.0 - faded) * t
}

/// Blends `colour` into the pixels within `radius` of `centre`, `opacity` in [0, 1], with a
/// one-pixel antialiased rim. Points outside the image, or not finite, draw nothing.
pub fn blend_disc(
    image: &mut RgbImage,
    centre: [f64; 2],
    radius: f64,
    colour: [u8; 3],
    opacity: f64,
) {
    blend_where(image, centre, centre, radius, colour, opacity);
}

/// Blends `colour` into the pixels within `width / 2` of the segment from `a` to `b`.
pub fn blend_segment(
    image: &mut RgbImage,
    a: [f64; 2],
    b: [f64; 2],
    width: f64,
    colour: [u8; 3],
    opacity: f64,
) {
    blend_where(image, a, b, width / 2.0, colour, opacity);
}

/// Blends `colour` into every pixel whose centre lies within `reach` of segment `a`-`b`
/// (coverage falls from 1 to 0 over the last pixel), scaled by `opacity`.
fn blend_where(
    image: &mut RgbImage,
    a: [f64; 2],
    b: [f64; 2],
    reach: f64,
    colour: [u8; 3],
    opacity: f64,
) {
    if !(a.iter().chain(&b).all(|c| c.is_finite()) && reach.is_finite() && opacity > 0.0) {
        return;
    }
    let opacity = opacity.min(1.0);
    let (w, h) = (image.width() as f64, image.height() as f64);
    let margin = reach + 0.5;
    let lo_u = (a[0].min(b[0]) - margin).floor().max(0.0);
    let hi_u = (a[0].max(b[0]) + margin).ceil().min(w - 1.0);
    let lo_v = (a[1].min(b[1]) - margin).floor().max(0.0);
    let hi_v = (a[1].max(b[1]) + margin).ceil().min(h - 1.0);
    if lo_u > hi_u || lo_v > hi_v {
        return;
    }
    for v in lo_v as u32..=hi_v as u32 {
        for u in lo_u as u32..=hi_u as u32 {
            let d = distance_to_segment([u as f64, v as f64], a, b);
            let coverage = (reach + 0.5 - d).clamp(0.0, 1.0);
            if coverage > 0.0 {
                let alpha = coverage * opacity;
                let pixel = image.get_pixel_mut(u, v);
                *pixel = Rgb(mix(pixel.0, colour, alpha));
            }
        }
    }
}

/// `under` with `over` laid on it at `alpha`.
pub fn mix(under: [u8; 3], over: [u8; 3], alpha: f64) -> [u8; 3] {
    let mut out = [0; 3];
    for i in 0..3 {
        out[i] = (over[i] as f64 * alpha + under[i] as f64 * (1.0 - alpha))
            .round()
            .clamp(0.0, 255.0) as u8;
    }
    out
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

/// One keypoint to draw: where, in which colour, how opaque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mark {
    /// Pixel `[u, v]`; `None`: not drawn (missing, behind the camera).
    pub at: Option<[f64; 2]>,
    /// Its colour.
    pub colour: [u8; 3],
    /// Its opacity in [0, 1].
    pub opacity: f64,
}

/// Draws the skeleton (`edges`: keypoint pairs with weights in [0, 1] setting their width, in
/// `edge_colour`, as opaque as the fainter end) and then the keypoints (discs of `radius`
/// with a dark rim) over `image`.
pub fn draw_labels(
    image: &mut RgbImage,
    marks: &[Mark],
    edges: &[([usize; 2], f64)],
    radius: f64,
    edge_colour: [u8; 3],
) {
    for &([a, b], weight) in edges {
        let (Some(ma), Some(mb)) = (marks.get(a), marks.get(b)) else {
            continue;
        };
        if let (Some(pa), Some(pb)) = (ma.at, mb.at) {
            let width = radius * (0.3 + 0.9 * weight.clamp(0.0, 1.0));
            let alpha = 0.9 * ma.opacity.min(mb.opacity);
            blend_segment(image, pa, pb, width, edge_colour, alpha);
        }
    }
    for mark in marks {
        if let Some(at) = mark.at {
            blend_disc(image, at, radius + 1.0, [0, 0, 0], 0.6 * mark.opacity);
            blend_disc(image, at, radius, mark.colour, mark.opacity);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_opaque_disc_sets_its_centre_and_leaves_far_pixels() {
        let mut image = RgbImage::from_pixel(20, 20, Rgb([10, 20, 30]));
        blend_disc(&mut image, [7.0, 11.0], 3.0, [255, 0, 0], 1.0);
        assert_eq!(image.get_pixel(7, 11).0, [255, 0, 0]);
        assert_eq!(image.get_pixel(7, 13).0, [255, 0, 0], "within the radius");
        assert_eq!(
            image.get_pixel(7, 14).0,
            [133, 10, 15],
            "on the rim: half covered"
        );
        assert_eq!(image.get_pixel(7, 16).0, [10, 20, 30], "beyond the rim");
        let rim = image.get_pixel(10, 12).0; // distance 3.16: partly covered
        assert!(rim[0] > 10 && rim[0] < 255, "{rim:?}");
    }

    #[test]
    fn a_faded_disc_blends_with_the_frame() {
        let mut image = RgbImage::from_pixel(9, 9, Rgb([0, 0, 200]));
        blend_disc(&mut image, [4.0, 4.0], 2.0, [200, 100, 0], 0.25);
        assert_eq!(image.get_pixel(4, 4).0, [50, 25, 150]);
    }

    #[test]
    fn points_off_the_image_or_not_finite_draw_nothing() {
        let blank = RgbImage::new(8, 8);
        let mut image = blank.clone();
        blend_disc(&mut image, [-20.0, 3.0], 2.0, [255; 3], 1.0);
        blend_disc(&mut image, [f64::NAN, 3.0], 2.0, [255; 3], 1.0);
        blend_segment(
            &mut image,
            [0.0, 0.0],
            [f64::INFINITY, 3.0],
            2.0,
            [255; 3],
            1.0,
        );
        assert_eq!(image, blank);
    }

    #[test]
    fn keypoint_colours_are_distinct_for_many_keypoints() {
        let colours: Vec<[u8; 3]> = (0..40).map(keypoint_colour).collect();
        for (i, a) in colours.iter().enumerate() {
            for b in &colours[..i] {
                assert_ne!(a, b, "keypoint {i}");
            }
        }
    }
}
