//! Zoom augmentation of training pairs (ours, not the paper's; subject-centred volumes only):
//! at each step the subject's cube shrinks about its centre by a random factor, so the subject
//! fills more of the cube and of every view, as a larger animal would. The stored windows
//! (those of the unshrunk cube) are resampled to the smaller cube's windows and the cameras
//! are cropped to them, so every projection stays exact.

use data::rng::Rng;
use data::window::Window;
use tch::{Kind, Tensor};

/// Sub-stream of the run's seed for zoom factors (independent of the sampler's and colours').
const ZOOM_STREAM: u64 = 0x2003;

/// The factor the cube of training step `step` (0-based) of a run seeded `seed` shrinks by,
/// drawn from [1, 1 + `zoom_in`]: a function of (seed, step) alone, so a resumed run draws the
/// same; exactly 1 when `zoom_in` is 0.
pub fn factor(zoom_in: f64, seed: u64, step: u64) -> f64 {
    if zoom_in == 0.0 {
        return 1.0;
    }
    Rng::new(seed)
        .fork(ZOOM_STREAM)
        .fork(step)
        .range(1.0, 1.0 + zoom_in)
}

/// The side of the stored frames of a run zooming in up to `zoom_in`: the input size grown by
/// the largest zoom, so that a shrunk cube's windows, resampled to the input size, keep as
/// much detail as the unshrunk cube's (every batch is resampled, zoomed or not, so all are
/// alike); the input size itself when the zoom is off.
pub fn stored_size(input_size: u32, zoom_in: f64) -> u32 {
    if zoom_in == 0.0 {
        return input_size;
    }
    (input_size as f64 * (1.0 + zoom_in)).ceil() as u32
}

/// Frame sets read from the store (`[N, V, 3, S, S]` u8 with S = `from_size`, set `n` view
/// `v` cut to `from[n][v]` and resized to S), resampled to the windows `to` (each inside its
/// `from` window, as a smaller cube's are) at `to_size`: `[N, V, 3, to_size, to_size]` u8,
/// bilinear at the half-pixel centres of the resize rule, edge pixels repeated where a window
/// reaches a rounding pixel past its source.
pub fn rewindow(
    pixels: &[u8],
    (from_size, to_size): (u32, u32),
    from: &[Vec<Window>],
    to: &[Vec<Window>],
) -> Vec<u8> {
    let (n, v) = (from.len() as i64, from[0].len() as i64);
    let (s, out) = (from_size as i64, to_size as i64);
    let theta: Vec<f32> = from
        .iter()
        .zip(to)
        .flat_map(|(from, to)| from.iter().zip(to).flat_map(|(a, b)| affine(a, b)))
        .collect();
    let theta = Tensor::from_slice(&theta).view([n * v, 2, 3]);
    let grid = Tensor::affine_grid_generator(&theta, [n * v, 3, out, out], false);
    let frames = Tensor::from_slice(pixels)
        .view([n * v, 3, s, s])
        .to_kind(Kind::Float);
    let resampled = frames
        .grid_sampler(&grid, 0, 1, false)
        .round()
        .clamp(0.0, 255.0)
        .to_kind(Kind::Uint8);
    Vec::<u8>::try_from(resampled.flatten(0, -1)).expect("u8 tensor to bytes")
}

/// The row-major 2 x 3 map from window `to`'s normalized image coordinates (align_corners =
/// false) to window `from`'s, whatever sizes they were resized to: normalized coordinate g of
/// `to` is frame pixel `x = to.x0 + (g + 1) to.side / 2 - 0.5`, which is `from`'s
/// `2 (x - from.x0 + 0.5) / from.side - 1`.
fn affine(from: &Window, to: &Window) -> [f32; 6] {
    let scale = to.side as f64 / from.side as f64;
    let shift = |t0: i64, f0: i64| {
        ((2 * (t0 - f0)) as f64 + to.side as f64 - from.side as f64) / from.side as f64
    };
    [
        scale as f32,
        0.0,
        shift(to.x0, from.x0) as f32,
        0.0,
        scale as f32,
        shift(to.y0, from.y0) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::windowed;
    use image::RgbImage;

    /// A smooth image whose channels are planes in (x, y): resampling it is exact up to the
    /// rounding to bytes.
    fn ramp() -> RgbImage {
        RgbImage::from_fn(200, 160, |x, y| {
            image::Rgb([
                (20.0 + 0.9 * x as f64) as u8,
                (10.0 + 1.2 * y as f64) as u8,
                (30.0 + 0.5 * x as f64 + 0.4 * y as f64) as u8,
            ])
        })
    }

    fn bytes(image: &RgbImage, window: &Window, size: u32) -> Vec<u8> {
        Vec::<u8>::try_from(windowed(image, window, size).flatten(0, -1)).unwrap()
    }

    #[test]
    fn a_rewindowed_frame_is_the_frame_cut_to_the_new_window() {
        let image = ramp();
        let size = 32;
        let big = Window {
            x0: 40,
            y0: 20,
            side: 128,
        };
        let small = Window {
            x0: 61,
            y0: 47,
            side: 90,
        };
        let stored = bytes(&image, &big, size);
        let got = rewindow(&stored, (size, size), &[vec![big]], &[vec![small]]);
        let want = bytes(&image, &small, size);
        let worst = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .max()
            .unwrap();
        // The stored frame was rounded to bytes once and the ramp floored; both add < 1 each.
        assert!(worst <= 2, "largest difference {worst}");
        // The same window changes nothing.
        assert_eq!(
            rewindow(&stored, (size, size), &[vec![big]], &[vec![big]]),
            stored
        );
        // From a larger stored side to the input side: the same frame, at the input side.
        let stored_large = bytes(&image, &big, 40);
        let got = rewindow(&stored_large, (40, size), &[vec![big]], &[vec![small]]);
        assert!(got.iter().zip(&want).all(|(a, b)| a.abs_diff(*b) <= 2));
    }

    #[test]
    fn each_view_of_each_set_takes_its_own_windows() {
        let image = ramp();
        let size = 16;
        let from = [
            Window {
                x0: 0,
                y0: 0,
                side: 160,
            },
            Window {
                x0: 30,
                y0: 10,
                side: 120,
            },
        ];
        let to = [
            Window {
                x0: 40,
                y0: 40,
                side: 80,
            },
            Window {
                x0: 50,
                y0: 30,
                side: 64,
            },
        ];
        let stored: Vec<u8> = from.iter().flat_map(|w| bytes(&image, w, size)).collect();
        let got = rewindow(&stored, (size, size), &[from.to_vec()], &[to.to_vec()]);
        let want: Vec<u8> = to.iter().flat_map(|w| bytes(&image, w, size)).collect();
        assert!(got.iter().zip(&want).all(|(a, b)| a.abs_diff(*b) <= 2));
        let swapped = rewindow(
            &stored,
            (size, size),
            &[from.to_vec()],
            &[vec![to[1], to[0]]],
        );
        assert!(swapped.iter().zip(&want).any(|(a, b)| a.abs_diff(*b) > 10));
    }

    #[test]
    fn factors_stay_in_range_and_depend_on_seed_and_step_only() {
        assert_eq!(factor(0.0, 3, 7), 1.0);
        let drawn: Vec<f64> = (0..200).map(|step| factor(0.25, 3, step)).collect();
        assert!(drawn.iter().all(|z| (1.0..=1.25).contains(z)));
        assert!(drawn.iter().any(|&z| z < 1.05) && drawn.iter().any(|&z| z > 1.2));
        assert_eq!(factor(0.25, 3, 17), drawn[17]);
        assert_ne!(factor(0.25, 4, 17), drawn[17]);
        assert_eq!(stored_size(64, 0.0), 64);
        assert_eq!(stored_size(64, 0.25), 80);
        assert_eq!(stored_size(64, 0.3), 84);
    }
}
