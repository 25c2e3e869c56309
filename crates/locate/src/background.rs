//! The static background of one view: the per-pixel, per-channel median of frames sampled
//! evenly over the session at the work size (their light matched to one another's), and the
//! view's foreground threshold from the differences of those same frames to it.

use super::light::matched_to;
use super::options::LocateOptions;
use super::threshold::Histogram;
use data::dataset::Session;
use data::DataError;
use image::RgbImage;

/// One view's background model.
#[derive(Clone, Debug, PartialEq)]
pub struct Background {
    /// The median image at the work size.
    pub image: RgbImage,
    /// Size `[width, height]` of the session's frames of this view.
    pub full_size: [u32; 2],
    /// Foreground threshold (strictly above it is foreground), grey levels of the largest
    /// channel difference.
    pub threshold: f64,
    /// Median of the differences of the sampled frames to the background (the noise level).
    pub noise_median: f64,
    /// Their median absolute deviation.
    pub noise_mad: f64,
}

/// Per pixel, the largest absolute difference over the three channels of two images of the
/// same size.
pub fn difference(frame: &RgbImage, background: &RgbImage) -> Vec<u8> {
    frame
        .as_raw()
        .chunks_exact(3)
        .zip(background.as_raw().chunks_exact(3))
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| x.abs_diff(y))
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// `count` frame indices spread evenly from the first to the last frame of a session of
/// `frame_count` frames (every frame when it has no more than `count`).
pub fn sample_frames(frame_count: usize, count: usize) -> Vec<usize> {
    if frame_count <= count || count < 2 {
        return (0..frame_count).collect();
    }
    let mut frames: Vec<usize> = (0..count)
        .map(|i| (i * (frame_count - 1) + (count - 1) / 2) / (count - 1))
        .collect();
    frames.dedup();
    frames
}

/// The size check every frame of the localiser (and of anything that measures frames against
/// its backgrounds) passes: the frame must be as large as the session's camera says.
pub fn check_size(
    session: &Session,
    view: usize,
    frame: usize,
    image: &RgbImage,
) -> Result<[u32; 2], DataError> {
    let camera = session.rig.cameras().get(view).ok_or_else(|| {
        DataError::session(
            &session.name,
            format!(
                "no camera for view {view} (the rig has {})",
                session.rig.len()
            ),
        )
    })?;
    let size = [image.width(), image.height()];
    if size != camera.size {
        return Err(DataError::session(
            &session.name,
            format!(
                "frame {frame} of view {view} ({}) is {}x{}, its calibration says {}x{}",
                camera.name, size[0], size[1], camera.size[0], camera.size[1]
            ),
        ));
    }
    Ok(size)
}

impl Background {
    /// The background of one view from frames sampled over its session (same size each, at
    /// least one): their per-pixel median, and the threshold `options` choose from their
    /// differences to it. With `options.correct_light`, each sample's light is first matched
    /// to the plain median's, and the background is the median of the matched samples (a
    /// frame taken while the lamp was bright then votes for the same grey levels as the
    /// others). `full_size` is the size of the view's frames before any resizing. This is
    /// the plain median: a subject resting in one place for most of the samples is in it
    /// (see [`crate::session_backgrounds`] for one without).
    pub fn from_samples(
        samples: &[RgbImage],
        full_size: [u32; 2],
        options: &LocateOptions,
    ) -> Self {
        Background::matched(samples, full_size, options).0
    }

    /// [`Background::from_samples`] and the samples as they are compared with it (their
    /// light matched to it with `options.correct_light`).
    pub(crate) fn matched(
        samples: &[RgbImage],
        full_size: [u32; 2],
        options: &LocateOptions,
    ) -> (Self, Vec<RgbImage>) {
        let mut image = median_image(samples);
        let matched = if options.correct_light {
            let matched: Vec<RgbImage> = samples.iter().map(|s| matched_to(s, &image)).collect();
            image = median_image(&matched);
            matched
        } else {
            samples.to_vec()
        };
        (
            Background::measured(image, &matched, full_size, options),
            matched,
        )
    }

    /// The background `image` of `samples` with the threshold `options` choose from their
    /// differences to it.
    pub(crate) fn measured(
        image: RgbImage,
        samples: &[RgbImage],
        full_size: [u32; 2],
        options: &LocateOptions,
    ) -> Self {
        let mut histogram = Histogram::default();
        for sample in samples {
            histogram.add(&difference(sample, &image));
        }
        Background {
            threshold: histogram.threshold(options.threshold, options.min_threshold),
            noise_median: histogram.median(),
            noise_mad: histogram.mad(),
            image,
            full_size,
        }
    }
}

/// The per-pixel, per-channel median of `samples` (same size each, at least one; an even
/// count averages the two middle values).
pub fn median_image(samples: &[RgbImage]) -> RgbImage {
    let Some(first) = samples.first() else {
        return RgbImage::new(1, 1);
    };
    let (w, h) = first.dimensions();
    let n = samples.len();
    let raws: Vec<&[u8]> = samples.iter().map(|s| s.as_raw().as_slice()).collect();
    let mut out = vec![0u8; first.as_raw().len()];
    let mut values = vec![0u8; n];
    for (p, target) in out.iter_mut().enumerate() {
        for (value, raw) in values.iter_mut().zip(&raws) {
            *value = raw.get(p).copied().unwrap_or(0);
        }
        values.sort_unstable();
        *target = if n % 2 == 1 {
            values[n / 2]
        } else {
            (u16::from(values[n / 2 - 1]) + u16::from(values[n / 2])).div_ceil(2) as u8
        };
    }
    RgbImage::from_raw(w, h, out).unwrap_or_else(|| RgbImage::new(w, h))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn samples_span_the_session() {
        assert_eq!(sample_frames(5, 32), vec![0, 1, 2, 3, 4]);
        let frames = sample_frames(900, 32);
        assert_eq!(frames.len(), 32);
        assert_eq!((frames[0], frames[31]), (0, 899));
        assert!(frames.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn a_subject_seen_in_a_minority_of_frames_leaves_the_median() {
        let background = Rgb([90, 100, 120]);
        let samples: Vec<RgbImage> = (0..7)
            .map(|i| {
                let mut image = RgbImage::from_pixel(8, 8, background);
                image.put_pixel(i, 3, Rgb([250, 10, 10]));
                image
            })
            .collect();
        let median = median_image(&samples);
        assert!(median.pixels().all(|p| *p == background));
    }
}
