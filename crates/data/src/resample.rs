//! Box downscaling of frames (to the localiser's work size, to the size of a picture's
//! panels), consistent with the project's half-pixel-centre convention
//! (`geometry::pixel::rescale_pixel`).

use image::RgbImage;

/// The work size of a `width` x `height` frame: the longest side brought down to at most
/// `work_size` pixels, the aspect ratio kept (never enlarged, at least 1 x 1).
pub fn work_dimensions(width: u32, height: u32, work_size: u32) -> (u32, u32) {
    let longest = width.max(height);
    if longest <= work_size || longest == 0 {
        return (width.max(1), height.max(1));
    }
    let scale = work_size as f64 / longest as f64;
    let side = |s: u32| ((s as f64 * scale).round() as u32).clamp(1, work_size);
    (side(width), side(height))
}

/// `image` reduced to `width` x `height` (each at most the image's own) by averaging every
/// source pixel into the output pixel whose footprint holds its centre: source column `x`
/// goes to output column `floor(x * width / image.width())`, and likewise for rows, so the
/// source pixels of output pixel `j` are centred on `rescale_pixel(j, width, image.width())`
/// as the geometry crate's resampling rule says. The same size returns a copy.
pub fn downscale(image: &RgbImage, width: u32, height: u32) -> RgbImage {
    let (sw, sh) = image.dimensions();
    if (sw, sh) == (width, height) || sw == 0 || sh == 0 {
        return image.clone();
    }
    let (width, height) = (width.clamp(1, sw), height.clamp(1, sh));
    let (w, h) = (width as usize, height as usize);
    let (sw, sh) = (sw as usize, sh as usize);
    // First source column (row) of every output column (row), and one past the last.
    let starts =
        |n: usize, out: usize| -> Vec<usize> { (0..=out).map(|j| (j * n).div_ceil(out)).collect() };
    let (xs, ys) = (starts(sw, w), starts(sh, h));
    let raw = image.as_raw();
    let mut out = vec![0u8; w * h * 3];
    let mut sums = vec![0u32; w * 3];
    for (i, target) in out.chunks_exact_mut(w * 3).enumerate() {
        sums.fill(0);
        for y in ys[i]..ys[i + 1] {
            let row = &raw[y * sw * 3..(y + 1) * sw * 3];
            for (j, sum) in sums.chunks_exact_mut(3).enumerate() {
                let (mut r, mut g, mut b) = (0u32, 0u32, 0u32);
                for p in row[xs[j] * 3..xs[j + 1] * 3].chunks_exact(3) {
                    r += u32::from(p[0]);
                    g += u32::from(p[1]);
                    b += u32::from(p[2]);
                }
                sum[0] += r;
                sum[1] += g;
                sum[2] += b;
            }
        }
        let rows = (ys[i + 1] - ys[i]) as u32;
        for (j, (value, sum)) in target
            .chunks_exact_mut(3)
            .zip(sums.chunks_exact(3))
            .enumerate()
        {
            let count = (rows * (xs[j + 1] - xs[j]) as u32).max(1);
            for c in 0..3 {
                value[c] = ((sum[c] + count / 2) / count) as u8;
            }
        }
    }
    RgbImage::from_raw(width, height, out).unwrap_or_else(|| RgbImage::new(width, height))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn work_dimensions_keep_the_aspect_and_never_enlarge() {
        assert_eq!(work_dimensions(128, 128, 160), (128, 128));
        assert_eq!(work_dimensions(1328, 1048, 160), (160, 126));
        assert_eq!(work_dimensions(1048, 1328, 160), (126, 160));
        assert_eq!(work_dimensions(320, 10, 160), (160, 5));
    }

    #[test]
    fn a_bright_pixel_lands_where_the_pixel_convention_says() {
        let mut image = RgbImage::new(40, 20);
        for (x, y) in [(8, 4), (9, 4), (8, 5), (9, 5)] {
            image.put_pixel(x, y, Rgb([200, 100, 40]));
        }
        let small = downscale(&image, 20, 10);
        // Source pixels 8-9 (centre 8.5) average into output pixel 4 (centre 8.5 in the source).
        assert_eq!(small.get_pixel(4, 2), &Rgb([200, 100, 40]));
        assert_eq!(geometry::pixel::rescale_pixel(4.0, 20, 40), 8.5);
        let total: u32 = small.pixels().map(|p| u32::from(p[0])).sum();
        assert_eq!(total, 200);
    }

    #[test]
    fn non_integer_factors_average_each_source_pixel_once() {
        let image = RgbImage::from_fn(1328, 1048, |x, y| {
            Rgb([(x % 256) as u8, (y % 256) as u8, 7])
        });
        let small = downscale(&image, 160, 126);
        assert_eq!(small.dimensions(), (160, 126));
        assert!(small.pixels().all(|p| p[2] == 7));
        // Output column 0 averages source columns 0..=8 (ceil(1328 / 160) = 9): mean 4.
        assert_eq!(small.get_pixel(0, 0)[0], 4);
        assert!(
            (f64::from(small.get_pixel(0, 0)[0]) - geometry::pixel::rescale_pixel(0.0, 160, 1328))
                .abs()
                < 0.6
        );
    }
}
