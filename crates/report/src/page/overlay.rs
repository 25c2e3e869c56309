//! The report page's views: a camera frame enlarged, with the keypoints and true joints
//! already projected into it (OpenCV convention, pixel centres at integers) drawn over it in
//! sharp discs, rings and segments, and the layout of every view of one frame set.

use draw::{disc, enlarge, ring, segment, Ink, Layout};
use geometry::pixel::rescale_pixel;
use image::RgbImage;

/// Colour of the ground-truth joints.
pub const TRUTH_COLOUR: [u8; 3] = [255, 255, 255];
/// Colour of the discovered skeleton's edges.
pub const EDGE_COLOUR: [u8; 3] = [255, 230, 90];
/// How the views of one frame set are laid side by side: 8 pixels apart on white.
pub const STRIP: Layout = Layout {
    gap: 8,
    border: 0,
    background: [255, 255, 255],
};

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
            segment(
                &mut image,
                scale(*pa),
                scale(*pb),
                width,
                Ink::sharp(EDGE_COLOUR),
            );
        }
    }
    for p in view.truth.iter().flatten() {
        let ink = Ink::sharp(TRUTH_COLOUR);
        ring(&mut image, scale(*p), 1.6 * unit, 0.6 * unit, ink);
    }
    for (k, p) in view.keypoints.iter().enumerate() {
        if let Some(p) = p {
            let ink = Ink::sharp(palette[k % palette.len()]);
            disc(&mut image, scale(*p), 1.4 * unit, ink);
        }
    }
    image
}
