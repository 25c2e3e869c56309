//! Every view's background of a session: the plain per-pixel medians, and, where no view
//! sees the subject in enough of the sampled frames, the backgrounds made again without it
//! ([`crate::subject_free`]).

use super::background::{check_size, sample_frames, Background};
use super::options::LocateOptions;
use super::subject_free::{absent, subject_free_image, unseen, worth_looking};
use data::dataset::Session;
use data::resample::{downscale, work_dimensions};
use data::DataError;
use image::RgbImage;
use rayon::prelude::*;

/// The background of every view of `session` (rig order) from
/// `options.background_frames` frames sampled over it. Views are worked on in parallel, one
/// per thread, each reading its frames in order, so memory holds the sampled frames (at the
/// work size) of at most as many views as there are threads. With
/// `options.subject_free_background`, when the frames that no view finds a subject in are
/// enough to look for a resting one ([`crate::subject_free`]), every view's frames are read
/// a second time and its background made without the subject.
pub fn estimate_backgrounds(
    session: &Session,
    options: &LocateOptions,
) -> Result<Vec<Background>, DataError> {
    options.validate()?;
    let frames = sample_frames(session.frame_count, options.background_frames);
    if frames.len() < 3 {
        return Err(DataError::session(
            &session.name,
            format!(
                "{} frames are too few for a background (at least 3)",
                session.frame_count
            ),
        ));
    }
    let load = |view: usize| -> Result<(Vec<RgbImage>, [u32; 2]), DataError> {
        let mut samples = Vec::with_capacity(frames.len());
        let mut full_size = [0u32; 2];
        for &t in &frames {
            let image = session.load_frame(view, t)?;
            full_size = check_size(session, view, t, &image)?;
            let (w, h) = work_dimensions(full_size[0], full_size[1], options.work_size);
            samples.push(downscale(&image, w, h));
        }
        Ok((samples, full_size))
    };
    let plain = (0..session.view_count())
        .into_par_iter()
        .map(|view| {
            let (samples, full_size) = load(view)?;
            let (plain, matched) = Background::matched(&samples, full_size, options);
            let absent = absent(&matched, &plain, options);
            Ok((plain, absent))
        })
        .collect::<Result<Vec<_>, DataError>>()?;
    let (plain, absent): (Vec<Background>, Vec<Vec<bool>>) = plain.into_iter().unzip();
    let unseen = unseen(&absent);
    if !(options.subject_free_background && worth_looking(&unseen)) {
        return Ok(plain);
    }
    plain
        .into_par_iter()
        .enumerate()
        .map(|(view, plain)| {
            let (samples, full_size) = load(view)?;
            let (_, matched) = Background::matched(&samples, full_size, options);
            Ok(without_resting_subject(plain, &matched, &unseen, options))
        })
        .collect()
}

/// The backgrounds of several views from frames sampled over one session, already in
/// memory (`[view]`: the samples, the same frames in the same order in every view, and the
/// size of the view's frames before any resizing): [`estimate_backgrounds`] on frames read
/// elsewhere.
pub fn backgrounds_of_views(
    views: &[(Vec<RgbImage>, [u32; 2])],
    options: &LocateOptions,
) -> Vec<Background> {
    let plain: Vec<(Background, Vec<RgbImage>)> = views
        .par_iter()
        .map(|(samples, full_size)| Background::matched(samples, *full_size, options))
        .collect();
    let absent: Vec<Vec<bool>> = plain
        .iter()
        .map(|(background, matched)| absent(matched, background, options))
        .collect();
    let unseen = unseen(&absent);
    let look = options.subject_free_background && worth_looking(&unseen);
    plain
        .into_par_iter()
        .map(|(background, matched)| {
            if look {
                without_resting_subject(background, &matched, &unseen, options)
            } else {
                background
            }
        })
        .collect()
}

/// The plain background `plain` made again without a resting subject
/// ([`subject_free_image`]) from its `matched` samples, given the samples no view sees a
/// subject in.
fn without_resting_subject(
    plain: Background,
    matched: &[RgbImage],
    unseen: &[bool],
    options: &LocateOptions,
) -> Background {
    let image = subject_free_image(matched, &plain, unseen, options);
    if image == plain.image {
        return plain;
    }
    Background::measured(image, matched, plain.full_size, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::background::median_image;
    use image::Rgb;

    const FLOOR: Rgb<u8> = Rgb([90, 100, 120]);
    const ANIMAL: Rgb<u8> = Rgb([230, 200, 40]);

    /// A 40 x 40 floor with a 6 x 6 animal whose top-left corner is at `at`.
    fn frame(at: Option<(u32, u32)>) -> RgbImage {
        let mut image = RgbImage::from_pixel(40, 40, FLOOR);
        if let Some((x0, y0)) = at {
            for y in y0..y0 + 6 {
                for x in x0..x0 + 6 {
                    image.put_pixel(x, y, ANIMAL);
                }
            }
        }
        image
    }

    /// 21 frames: the animal walks diagonally for 7 frames to (20, 22), then rests at
    /// (20, 24) for 14.
    fn resting_session() -> Vec<RgbImage> {
        (0..21)
            .map(|i| {
                frame(Some(if i < 7 {
                    (2 + 3 * i, 4 + 3 * i)
                } else {
                    (20, 24)
                }))
            })
            .collect()
    }

    /// Every view's background from its samples (40 x 40 each), with or without the
    /// subject-free median.
    fn backgrounds(views: &[Vec<RgbImage>], subject_free_background: bool) -> Vec<RgbImage> {
        let options = LocateOptions {
            subject_free_background,
            ..LocateOptions::default()
        };
        let views: Vec<(Vec<RgbImage>, [u32; 2])> =
            views.iter().map(|v| (v.clone(), [40, 40])).collect();
        backgrounds_of_views(&views, &options)
            .into_iter()
            .map(|b| b.image)
            .collect()
    }

    #[test]
    fn a_subject_resting_for_most_frames_is_in_the_plain_median_and_not_in_this_one() {
        let samples = resting_session();
        let plain = backgrounds(std::slice::from_ref(&samples), false);
        assert_eq!(plain[0], median_image(&samples));
        assert_eq!(
            *plain[0].get_pixel(22, 26),
            ANIMAL,
            "the plain median's ghost"
        );
        let free = backgrounds(&[samples], true);
        assert!(
            free[0].pixels().all(|p| *p == FLOOR),
            "every pixel is the floor again"
        );
    }

    #[test]
    fn a_subject_that_never_leaves_its_place_keeps_the_plain_median() {
        let samples: Vec<RgbImage> = (0..9).map(|_| frame(Some((20, 24)))).collect();
        assert_eq!(
            backgrounds(std::slice::from_ref(&samples), true),
            backgrounds(&[samples], false)
        );
    }

    #[test]
    fn a_view_that_rarely_sees_the_subject_while_another_does_keeps_the_plain_median() {
        // Out of the first view in 16 of 24 frames; in 5 of the other 8 it stays in one
        // place. The second view sees it walk in every frame.
        let rarely: Vec<RgbImage> = (0..24)
            .map(|i| match i {
                0..=4 => frame(Some((20, 24))),
                5..=7 => frame(Some((2 + 8 * (i - 5), 4))),
                _ => frame(None),
            })
            .collect();
        let always: Vec<RgbImage> = (0..24).map(|i| frame(Some((1 + i, 30)))).collect();
        let views = [rarely, always];
        let plain = backgrounds(&views, false);
        assert!(plain[0].pixels().all(|p| *p == FLOOR));
        assert_eq!(backgrounds(&views, true), plain);
    }
}
