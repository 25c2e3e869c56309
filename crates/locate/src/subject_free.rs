//! A background that does not hold a resting subject: each pixel's median is taken over the
//! sampled frames in which the subject is elsewhere.
//!
//! A plain per-pixel median keeps the empty scene only where the subject covers a pixel in
//! fewer than half of the sampled frames. An animal that rests or sleeps in one place for
//! most of a session becomes part of that background: it is then not found while it rests,
//! and while it is elsewhere the floor it rested on is found as well, a ghost as large as
//! the animal and often larger (its own shadow is removed, the ghost's absent shadow is not).
//!
//! The sign of it is frames in which no view finds a subject against the plain medians: a
//! subject cannot leave every view of a rig built to film it at once, so in those frames it
//! is inside the medians, at rest (a view alone cannot tell that from a subject out of its
//! field). When at least a quarter of the sampled frames are such, each view's background
//! is made again:
//! - the median of the other frames, in which the subject is seen (somewhere), is a first
//!   estimate: the subject moves between them, so it covers each pixel in few of them, and
//!   its resting place shows the empty floor;
//! - each frame is measured against the estimate, the boxes around every part of it that
//!   differs (the subject, its shadow, anything else that moves; each widened by a margin)
//!   are added to the frame's boxes, and each pixel's median is taken over the frames with
//!   no box there, a frame still unseen not voting; a pixel with fewer than [`MIN_VOTES`]
//!   votes keeps the first estimate. That is repeated, boxes only ever added (so that a
//!   subject taken back into the background cannot shrink its own box and take more of
//!   itself in), until no box is new, at most [`MAX_PASSES`] times.
//!
//! A view keeps its plain median when fewer than half of the unseen frames find a subject in
//! it against the new background (the subject rested out of its field, or hidden). Nothing
//! changes for a subject that keeps moving (every frame sees it somewhere), and a subject
//! that never leaves its place, or that moves enough while it rests to be seen, is left as
//! the plain median leaves it.

use super::background::Background;
use super::components::components;
use super::foreground::foreground_masks;
use super::morphology::Mask;
use super::options::LocateOptions;
use image::RgbImage;

/// Fewest uncovered frames that may decide a pixel's background.
pub const MIN_VOTES: usize = 3;

/// Most times the boxes are measured and the median taken again (it stops sooner when the
/// boxes no longer change).
pub const MAX_PASSES: usize = 4;

/// A box's margin on each side: this fraction of its longer side, and at least
/// [`MIN_MARGIN`] pixels (the mixed pixels at a blob's edge, a tail the opening removed).
const MARGIN_FRACTION: f64 = 0.25;

/// Smallest margin of a box, pixels.
const MIN_MARGIN: usize = 2;

/// Inclusive pixel bounds `[x0, y0, x1, y1]`.
type PixelBox = [usize; 4];

/// Where a sampled frame votes for the background: nowhere (`None`: no subject was found in
/// it), or outside these boxes (none: at every pixel).
type Vote = Option<Vec<PixelBox>>;

/// Per sample, true when the localiser finds no subject in it against `background` (its
/// foreground is empty, too small or too large).
pub fn absent(samples: &[RgbImage], background: &Background, options: &LocateOptions) -> Vec<bool> {
    samples
        .iter()
        .map(|sample| {
            foreground_masks(sample, background, options)
                .subject(options)
                .is_none()
        })
        .collect()
}

/// The sampled frames that no view sees a subject in, from each view's [`absent`] flags
/// (`[view][sample]`, the same samples in every view): a subject cannot leave every view of
/// a rig built to film it at once, so in those frames it is inside the plain medians.
pub fn unseen(absent_per_view: &[Vec<bool>]) -> Vec<bool> {
    let samples = absent_per_view.first().map_or(0, Vec::len);
    (0..samples)
        .map(|i| {
            absent_per_view
                .iter()
                .all(|view| view.get(i) == Some(&true))
        })
        .collect()
}

/// True when enough sampled frames are [`unseen`] for a resting subject to be looked for
/// (at least a quarter of them, and at least [`MIN_VOTES`]), and not all of them are.
pub fn worth_looking(unseen: &[bool]) -> bool {
    let count = unseen.iter().filter(|&&u| u).count();
    count >= MIN_VOTES.max(unseen.len() / 4) && count < unseen.len()
}

/// The background image of one view's `samples` (same size each, at least one; their light
/// already matched to `plain`'s when the options correct light) with the subject left out of
/// each pixel's median, given `plain`, their background by a plain median, and the samples
/// no view sees a subject in (`unseen`, see [`unseen`]). The plain median itself when
/// [`worth_looking`] says no, or when fewer than half of the unseen frames find the subject
/// against the new background in this view.
pub fn subject_free_image(
    samples: &[RgbImage],
    plain: &Background,
    unseen: &[bool],
    options: &LocateOptions,
) -> RgbImage {
    if !worth_looking(unseen) {
        return plain.image.clone();
    }
    let seen: Vec<Vote> = unseen.iter().map(|&u| (!u).then(Vec::new)).collect();
    let first = median_of_votes(samples, &seen, &plain.image);
    let mut background = Background {
        image: first.clone(),
        ..plain.clone()
    };
    let mut votes = seen;
    let mut found_in_unseen = vec![false; samples.len()];
    for _ in 0..MAX_PASSES {
        let mut grew = false;
        let found = changes(samples, &background, options);
        for ((vote, found), hit) in votes.iter_mut().zip(found).zip(&mut found_in_unseen) {
            let Some(found) = found else { continue };
            *hit = true;
            let boxes = vote.get_or_insert_with(Vec::new);
            for b in found {
                if !boxes.iter().any(|k| contains(k, &b)) {
                    boxes.push(b);
                    grew = true;
                }
            }
        }
        if !grew {
            break;
        }
        background.image = median_of_votes(samples, &votes, &first);
    }
    let resting = unseen.iter().filter(|&&u| u).count();
    let found = unseen
        .iter()
        .zip(&found_in_unseen)
        .filter(|(&u, &hit)| u && hit)
        .count();
    if 2 * found < resting {
        return plain.image.clone();
    }
    background.image
}

/// True when box `outer` holds box `inner`.
fn contains(outer: &PixelBox, inner: &PixelBox) -> bool {
    outer[0] <= inner[0] && outer[1] <= inner[1] && outer[2] >= inner[2] && outer[3] >= inner[3]
}

/// Per sample, `None` when no subject is found against `background` (as the localiser finds
/// it), else the boxes around every part of the image that differs from it: the components
/// of at least `options.min_area` pixels of the opened mask above the threshold, cast
/// shadows included (the subject changes those too), each widened by the margin and
/// clipped to the image.
fn changes(samples: &[RgbImage], background: &Background, options: &LocateOptions) -> Vec<Vote> {
    samples
        .iter()
        .map(|sample| {
            let masks = foreground_masks(sample, background, options);
            masks.subject(options)?;
            let changed = Mask {
                data: masks
                    .diff
                    .iter()
                    .map(|&d| u8::from(f64::from(d) > background.threshold))
                    .collect(),
                ..masks.raw.clone()
            }
            .opened(options.opening_radius as usize);
            Some(
                components(&changed, &[])
                    .into_iter()
                    .take_while(|c| c.area >= options.min_area)
                    .map(|c| widened(c.bounds, sample.width(), sample.height()))
                    .collect(),
            )
        })
        .collect()
}

/// `bounds` widened by the margin on every side, clipped to a `width` x `height` image.
fn widened(bounds: PixelBox, width: u32, height: u32) -> PixelBox {
    let [x0, y0, x1, y1] = bounds;
    let longer = (x1 - x0).max(y1 - y0) + 1;
    let margin = ((MARGIN_FRACTION * longer as f64).ceil() as usize).max(MIN_MARGIN);
    [
        x0.saturating_sub(margin),
        y0.saturating_sub(margin),
        (x1 + margin).min(width as usize - 1),
        (y1 + margin).min(height as usize - 1),
    ]
}

/// Per pixel and channel, the median of the samples that vote there (an even count averages
/// the two middle values); `fallback`'s value where fewer than [`MIN_VOTES`] samples vote.
fn median_of_votes(samples: &[RgbImage], votes: &[Vote], fallback: &RgbImage) -> RgbImage {
    let (w, h) = fallback.dimensions();
    let (w, h) = (w as usize, h as usize);
    let mut out = fallback.as_raw().clone();
    let raws: Vec<&[u8]> = samples.iter().map(|s| s.as_raw().as_slice()).collect();
    let mut voting = vec![vec![false; w]; samples.len()];
    let mut values: [Vec<u8>; 3] = Default::default();
    for y in 0..h {
        for (row, vote) in voting.iter_mut().zip(votes) {
            row.fill(vote.is_some());
            for b in vote.iter().flatten().filter(|b| (b[1]..=b[3]).contains(&y)) {
                row[b[0]..=b[2]].fill(false);
            }
        }
        for x in 0..w {
            for v in &mut values {
                v.clear();
            }
            let at = 3 * (y * w + x);
            for (raw, row) in raws.iter().zip(&voting) {
                if row[x] {
                    for (v, &c) in values.iter_mut().zip(&raw[at..at + 3]) {
                        v.push(c);
                    }
                }
            }
            if values[0].len() < MIN_VOTES {
                continue;
            }
            for (c, v) in values.iter_mut().enumerate() {
                v.sort_unstable();
                let n = v.len();
                out[at + c] = if n % 2 == 1 {
                    v[n / 2]
                } else {
                    (u16::from(v[n / 2 - 1]) + u16::from(v[n / 2])).div_ceil(2) as u8
                };
            }
        }
    }
    RgbImage::from_raw(w as u32, h as u32, out).unwrap_or_else(|| fallback.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn frames_are_unseen_when_no_view_finds_a_subject() {
        let absent = [
            vec![true, true, false, true],
            vec![true, false, false, true],
        ];
        assert_eq!(unseen(&absent), vec![true, false, false, true]);
        assert!(!worth_looking(&[
            true, false, false, false, false, false, false, false
        ]));
        assert!(worth_looking(&[
            true, true, true, false, false, false, false, false
        ]));
        assert!(!worth_looking(&[true; 8]));
    }

    #[test]
    fn pixels_with_fewer_than_three_votes_keep_the_plain_median() {
        let samples: Vec<RgbImage> = (0..4)
            .map(|i| RgbImage::from_pixel(4, 4, Rgb([10 * i, 0, 0])))
            .collect();
        let fallback = RgbImage::from_pixel(4, 4, Rgb([99, 99, 99]));
        let votes = [
            Some(vec![[0, 0, 3, 1], [2, 2, 3, 3]]),
            None,
            Some(Vec::new()),
            Some(vec![[0, 0, 1, 1]]),
        ];
        let image = median_of_votes(&samples, &votes, &fallback);
        assert_eq!(*image.get_pixel(3, 3), Rgb([99, 99, 99]), "two votes");
        assert_eq!(*image.get_pixel(0, 3), Rgb([20, 0, 0]), "three votes");
        let all_vote = median_of_votes(&samples, &vec![Some(Vec::new()); 4], &fallback);
        assert_eq!(
            *all_vote.get_pixel(3, 3),
            Rgb([15, 0, 0]),
            "even count: the middle two"
        );
    }

    #[test]
    fn boxes_widen_by_a_quarter_of_their_longer_side_inside_the_image() {
        assert_eq!(widened([10, 10, 17, 13], 40, 40), [8, 8, 19, 15]);
        assert_eq!(widened([0, 30, 3, 39], 40, 40), [0, 27, 6, 39]);
    }
}
