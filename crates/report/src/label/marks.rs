//! The labels drawn over a frame: the colour of every keypoint, the opacity its confidence
//! gives it, and the keypoints and skeleton as smooth (anti-aliased), blended discs and
//! segments at pixel coordinates (OpenCV convention, pixel centres at integers).

use crate::page::plots::PALETTE;
use draw::{disc, segment, Ink};
use image::RgbImage;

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
/// use report::label::marks::keypoint_colour;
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
/// use report::label::marks::opacity;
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
            let ink = Ink::smooth(edge_colour, ma.opacity.min(mb.opacity));
            draw_edge(image, [pa, pb], weight, radius, ink);
        }
    }
    for mark in marks {
        if let Some(at) = mark.at {
            draw_keypoint(image, at, radius, Ink::smooth(mark.colour, mark.opacity));
        }
    }
}

/// One edge of the skeleton from `ends[0]` to `ends[1]`: wider with its `weight` in [0, 1]
/// (0.3 to 1.2 times the keypoints' `radius`), 0.9 times as opaque as `ink`.
pub fn draw_edge(image: &mut RgbImage, ends: [[f64; 2]; 2], weight: f64, radius: f64, ink: Ink) {
    let width = radius * (0.3 + 0.9 * weight.clamp(0.0, 1.0));
    let ink = Ink {
        opacity: 0.9 * ink.opacity,
        ..ink
    };
    segment(image, ends[0], ends[1], width, ink);
}

/// One keypoint: a disc of `radius` in `ink` over a dark rim one pixel wider.
pub fn draw_keypoint(image: &mut RgbImage, at: [f64; 2], radius: f64, ink: Ink) {
    let rim = Ink {
        colour: [0, 0, 0],
        opacity: 0.6 * ink.opacity,
        ..ink
    };
    disc(image, at, radius + 1.0, rim);
    disc(image, at, radius, ink);
}

#[cfg(test)]
mod tests {
    use super::*;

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
