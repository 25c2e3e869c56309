//! The subject in one view of one frame: `|frame - background|` (largest channel, the frame's
//! light first matched to the background's) above the view's threshold, cast shadows
//! removed, a morphological opening against speckle, the thin parts of the surviving blobs
//! restored (reconstruction), and the largest connected component (or the whole mask),
//! reported in full-resolution pixels with a confidence.

use super::background::{difference, Background};
use super::components::{label, Component};
use super::light::matched_to;
use super::morphology::Mask;
use super::options::{CentreMethod, LocateOptions, ShadowModel};
use data::resample::downscale;
use geometry::pixel::rescale_pixel;
use image::RgbImage;
use std::borrow::Cow;

/// Where a view saw the subject in one frame. Coordinates follow the geometry crate's
/// convention (pixel centres at integers) in the full-resolution frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewDetection {
    /// 2D centre, full-resolution pixels.
    pub centre: [f64; 2],
    /// Foreground area, full-resolution pixels.
    pub area: f64,
    /// Bounding box `[x0, y0, x1, y1]`: the outer edges of its extreme pixels, full-resolution
    /// pixel coordinates (so `x1 - x0` is its width).
    pub bbox: [f64; 4],
    /// In [0, 1]: the share of the foreground in the chosen component, times
    /// `area / (area + min_area)` (tiny blobs are uncertain), halved when the component
    /// touches the image border (its centre is then biased towards the inside).
    pub confidence: f64,
    /// True when the foreground touches the image border.
    pub touches_border: bool,
}

impl ViewDetection {
    /// Radius of the disc with the foreground's area, full-resolution pixels (the scale of
    /// the centre's uncertainty).
    pub fn radius(&self) -> f64 {
        (self.area / std::f64::consts::PI).sqrt()
    }

    /// Width and height of the bounding box, full-resolution pixels.
    pub fn extent(&self) -> [f64; 2] {
        [self.bbox[2] - self.bbox[0], self.bbox[3] - self.bbox[1]]
    }
}

/// The foreground of a work-size frame, mask by mask.
#[derive(Clone, Debug, PartialEq)]
pub struct ForegroundMasks {
    /// Above the view's threshold and not a shadow.
    pub raw: Mask,
    /// `raw` opened (speckle and thin parts removed): the solid body the centre is taken from.
    pub core: Mask,
    /// `raw` reconstructed from `core` (thin parts of the surviving blobs restored), or
    /// `core` itself when `options.reconstruct` is off: the subject's extent.
    pub region: Mask,
    /// Per pixel, the largest channel difference to the background.
    pub diff: Vec<u8>,
}

impl ForegroundMasks {
    /// The masks the subject is measured on, `(region, core)`: the region and core masks, or
    /// the unopened mask for both when the opening leaves less than `options.min_area` (a
    /// subject only a few pixels wide does not survive it). `None` when that foreground is
    /// smaller than `options.min_area` or covers more than `options.max_foreground_fraction`
    /// of the image.
    pub fn subject(&self, options: &LocateOptions) -> Option<(&Mask, &Mask)> {
        let (region, core) = if self.region.count() >= options.min_area {
            (&self.region, &self.core)
        } else {
            (&self.raw, &self.raw)
        };
        let total = region.count();
        let pixels = (region.width * region.height) as f64;
        if total < options.min_area || total as f64 > options.max_foreground_fraction * pixels {
            return None;
        }
        Some((region, core))
    }
}

/// The foreground masks of a work-size frame (its light matched to the background's,
/// thresholded, shadows removed, opened, thin parts reconstructed, as `options` say) and its
/// per-pixel differences.
pub fn foreground_masks(
    work: &RgbImage,
    background: &Background,
    options: &LocateOptions,
) -> ForegroundMasks {
    let work = if options.correct_light {
        Cow::Owned(matched_to(work, &background.image))
    } else {
        Cow::Borrowed(work)
    };
    let diff = difference(&work, &background.image);
    let data = diff
        .iter()
        .zip(work.as_raw().chunks_exact(3))
        .zip(background.image.as_raw().chunks_exact(3))
        .map(|((&d, f), b)| {
            let above = f64::from(d) > background.threshold;
            let shadow = above && options.shadows.is_some_and(|s| is_shadow(f, b, &s));
            u8::from(above && !shadow)
        })
        .collect();
    let raw = Mask {
        width: work.width() as usize,
        height: work.height() as usize,
        data,
    };
    let core = raw.opened(options.opening_radius as usize);
    let region = if options.reconstruct && options.opening_radius > 0 {
        raw.reconstructed_from(&core)
    } else {
        core.clone()
    };
    ForegroundMasks {
        raw,
        core,
        region,
        diff,
    }
}

/// True when the frame pixel `f` is the background pixel `b` dimmed by a shadow (see
/// [`ShadowModel`]).
fn is_shadow(f: &[u8], b: &[u8], model: &ShadowModel) -> bool {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (&f, &b) in f.iter().zip(b) {
        let ratio = (f64::from(f) + 1.0) / (f64::from(b) + 1.0);
        lo = lo.min(ratio);
        hi = hi.max(ratio);
    }
    lo >= model.darkest && hi < 1.0 && hi - lo <= model.chroma
}

/// The subject in `frame` (a full-resolution frame of the view `background` models), or
/// `None` when its foreground is empty, smaller than `options.min_area` work pixels, or
/// covers more than `options.max_foreground_fraction` of the image.
///
/// The subject is the largest component of the region mask (or, for
/// [`CentreMethod::MaskCentroid`], the whole mask): its area and bounding box describe the
/// subject, thin parts included. Its centre is the centroid of its core pixels (the
/// opened mask): the thin parts the reconstruction restores are mostly legs, a tail and the
/// mixed pixels along the shadow's edge, which pull the centre towards the floor (measured
/// on the synthetic rodent: 8-11 mm lower). When the core holds fewer than
/// `options.min_area` pixels (a subject only a few pixels wide) the whole region's
/// centroid is used, and when even the opened region is that small, the unopened mask
/// (a subject a few pixels wide does not survive a 3 x 3 opening; a lone speckle is still
/// refused by `min_area`).
pub fn detect(
    frame: &RgbImage,
    background: &Background,
    options: &LocateOptions,
) -> Option<ViewDetection> {
    let (w, h) = background.image.dimensions();
    let work = downscale(frame, w, h);
    let masks = foreground_masks(&work, background, options);
    let (region_mask, core_mask) = masks.subject(options)?;
    let total = region_mask.count();
    let (labels, found) = label(region_mask, &masks.diff);
    let largest = found.first()?;
    if largest.area < options.min_area {
        return None;
    }
    let (region, weighted) = match options.centre {
        CentreMethod::LargestComponent => (largest.clone(), false),
        CentreMethod::MaskCentroid => (union_of(&found), true),
    };
    let mut core = Component::empty();
    for (p, (&l, &c)) in labels.iter().zip(&core_mask.data).enumerate() {
        if c != 0 && (l == 1 || (weighted && l != 0)) {
            core.add(p % w as usize, p / w as usize, f64::from(masks.diff[p]));
        }
    }
    let centred = if core.area >= options.min_area {
        &core
    } else {
        &region
    };
    let centre = if weighted {
        centred.weighted_centroid()
    } else {
        centred.centroid()
    };
    let [full_w, full_h] = background.full_size;
    let x = |u: f64| rescale_pixel(u, w, full_w);
    let y = |v: f64| rescale_pixel(v, h, full_h);
    let pixel_area = (full_w as f64 / w as f64) * (full_h as f64 / h as f64);
    let dominance = largest.area as f64 / total as f64;
    let area = region.area as f64;
    let size = area / (area + options.min_area as f64);
    let border = if region.touches_border { 0.5 } else { 1.0 };
    let bounds = region.bounds;
    Some(ViewDetection {
        centre: [x(centre[0]), y(centre[1])],
        area: area * pixel_area,
        bbox: [
            x(bounds[0] as f64 - 0.5),
            y(bounds[1] as f64 - 0.5),
            x(bounds[2] as f64 + 0.5),
            y(bounds[3] as f64 + 0.5),
        ],
        confidence: dominance * size * border,
        touches_border: region.touches_border,
    })
}

/// All components as one (sums added, bounds joined).
fn union_of(found: &[Component]) -> Component {
    found.iter().fold(Component::empty(), |acc, c| Component {
        area: acc.area + c.area,
        sum: [acc.sum[0] + c.sum[0], acc.sum[1] + c.sum[1]],
        mass: acc.mass + c.mass,
        weighted_sum: [
            acc.weighted_sum[0] + c.weighted_sum[0],
            acc.weighted_sum[1] + c.weighted_sum[1],
        ],
        bounds: [
            acc.bounds[0].min(c.bounds[0]),
            acc.bounds[1].min(c.bounds[1]),
            acc.bounds[2].max(c.bounds[2]),
            acc.bounds[3].max(c.bounds[3]),
        ],
        touches_border: acc.touches_border || c.touches_border,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    fn background(size: u32, full: u32) -> Background {
        Background {
            image: RgbImage::from_pixel(size, size, Rgb([90, 100, 120])),
            full_size: [full, full],
            threshold: 15.0,
            noise_median: 0.0,
            noise_mad: 0.0,
        }
    }

    #[test]
    fn a_square_subject_is_found_at_its_centre_in_full_resolution() {
        let full = 64;
        let mut frame = RgbImage::from_pixel(full, full, Rgb([90, 100, 120]));
        for x in 20..30 {
            for y in 40..46 {
                frame.put_pixel(x, y, Rgb([200, 150, 100]));
            }
        }
        // A speckle far away is opened out.
        frame.put_pixel(5, 5, Rgb([255, 255, 255]));
        let options = LocateOptions::default();
        for work in [64, 32] {
            let d = detect(&frame, &background(work, full), &options).unwrap();
            assert!((d.centre[0] - 24.5).abs() < 1e-9, "{work}: {:?}", d.centre);
            assert!((d.centre[1] - 42.5).abs() < 1e-9, "{work}: {:?}", d.centre);
            assert!((d.area - 60.0).abs() < 1e-9, "{work}: {}", d.area);
            assert_eq!(d.bbox, [19.5, 39.5, 29.5, 45.5]);
            assert!(d.confidence > 0.7, "{}", d.confidence);
        }
    }

    #[test]
    fn an_unchanged_frame_has_no_subject() {
        let frame = RgbImage::from_pixel(32, 32, Rgb([90, 100, 120]));
        assert!(detect(&frame, &background(32, 32), &LocateOptions::default()).is_none());
    }
}
