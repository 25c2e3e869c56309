//! Light correction: a frame's brightness brought to its background's before the two are
//! compared. Auto-exposure, gain and white-balance changes, a lamp's flicker and a slow
//! drift of the room light scale every pixel of a view's channel by about the same factor;
//! uncorrected, a change of a few per cent moves the whole static scene across the
//! foreground threshold (a bright floor at grey level 200 differs by 10 levels at 5 %).
//!
//! The factor of a channel is the median, over the pixels, of the ratio frame / background:
//! the subject, its shadow and other foreground cover a minority of the pixels, so the
//! median is the ratio of the static scene. Pixels darker than [`DARKEST_REFERENCE`] in the
//! background are left out (their ratio is mostly noise). Written by hand: a per-channel
//! median ratio is a few lines, and no image crate offers it.

use image::RgbImage;

/// Background pixels darker than this (grey levels) do not vote for a channel's gain.
pub const DARKEST_REFERENCE: u8 = 16;

/// Fewer voting pixels than this leave the frame as it is (gain 1).
const MIN_VOTES: usize = 64;

/// Gains outside this range are clamped: a frame more than 4x brighter or darker than its
/// background is a different scene, which the foreground fraction check then refuses.
const GAIN_RANGE: (f32, f32) = (0.25, 4.0);

/// At most this many pixels vote per channel (evenly strided), so that the cost stays small
/// beside the foreground work at any image size.
const MAX_VOTES: usize = 16_384;

/// Per channel, the factor by which `frame` is brighter than `reference` (same size): the
/// median of their pixels' ratios where the reference is not dark. 1 where too few pixels
/// vote.
pub fn channel_gains(frame: &RgbImage, reference: &RgbImage) -> [f32; 3] {
    let pixels = frame.as_raw().len() / 3;
    let stride = pixels.div_ceil(MAX_VOTES).max(1);
    let mut ratios: [Vec<f32>; 3] = Default::default();
    for (f, r) in frame
        .as_raw()
        .chunks_exact(3)
        .zip(reference.as_raw().chunks_exact(3))
        .step_by(stride)
    {
        for c in 0..3 {
            if r[c] >= DARKEST_REFERENCE {
                ratios[c].push(f32::from(f[c]) / f32::from(r[c]));
            }
        }
    }
    ratios.map(|mut votes| {
        if votes.len() < MIN_VOTES {
            return 1.0;
        }
        let middle = votes.len() / 2;
        let (_, median, _) = votes.select_nth_unstable_by(middle, f32::total_cmp);
        median.clamp(GAIN_RANGE.0, GAIN_RANGE.1)
    })
}

/// `frame` divided by `gains`, channel by channel (rounded, clamped to 0-255).
pub fn divided(frame: &RgbImage, gains: [f32; 3]) -> RgbImage {
    let mut out = frame.clone();
    for (i, value) in out.iter_mut().enumerate() {
        *value = (f32::from(*value) / gains[i % 3]).round().clamp(0.0, 255.0) as u8;
    }
    out
}

/// `frame` with the brightness of `reference`: divided by [`channel_gains`].
pub fn matched_to(frame: &RgbImage, reference: &RgbImage) -> RgbImage {
    divided(frame, channel_gains(frame, reference))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A textured scene (a ramp in each channel) so that ratios are taken over many levels.
    fn scene() -> RgbImage {
        RgbImage::from_fn(64, 48, |x, y| {
            Rgb([(40 + 2 * x) as u8, (60 + 3 * y) as u8, (30 + x + y) as u8])
        })
    }

    #[test]
    fn a_scaled_frame_with_a_subject_gives_back_its_channel_gains() {
        let reference = scene();
        let gains = [1.25, 0.9, 1.1];
        let mut frame = divided(&reference, gains.map(|g| 1.0 / g));
        // A subject covering a fifth of the image does not move the medians.
        for x in 10..30 {
            for y in 10..40 {
                frame.put_pixel(x, y, Rgb([250, 20, 200]));
            }
        }
        let found = channel_gains(&frame, &reference);
        for (f, g) in found.iter().zip(gains) {
            assert!((f - g).abs() < 0.02, "{found:?} against {gains:?}");
        }
        // Matched back, the static scene is the reference to within rounding.
        let matched = matched_to(&frame, &reference);
        let mut worst = 0u8;
        for (x, y, p) in matched.enumerate_pixels() {
            if !(10..30).contains(&x) || !(10..40).contains(&y) {
                for c in 0..3 {
                    worst = worst.max(p[c].abs_diff(reference.get_pixel(x, y)[c]));
                }
            }
        }
        assert!(worst <= 2, "largest difference left {worst}");
    }

    #[test]
    fn an_unchanged_frame_is_left_as_it_is() {
        let reference = scene();
        assert_eq!(channel_gains(&reference, &reference), [1.0; 3]);
        assert_eq!(matched_to(&reference, &reference), reference);
    }

    #[test]
    fn a_dark_reference_does_not_vote_and_extreme_gains_are_clamped() {
        let dark = RgbImage::from_pixel(32, 32, Rgb([5, 5, 5]));
        let frame = RgbImage::from_pixel(32, 32, Rgb([200, 200, 200]));
        assert_eq!(channel_gains(&frame, &dark), [1.0; 3]);
        let grey = RgbImage::from_pixel(32, 32, Rgb([20, 20, 20]));
        assert_eq!(channel_gains(&frame, &grey), [4.0; 3]);
    }
}
