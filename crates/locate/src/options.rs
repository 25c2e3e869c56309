//! Settings of the label-free subject localiser ([`LocateOptions`]), their defaults and their
//! validation.

use data::DataError;
use serde::{Deserialize, Serialize};

/// How the foreground threshold of a view is chosen from the statistics of its differences
/// to the background (pooled over the frames sampled for the background).
///
/// The default is [`ThresholdMethod::Noise`]: the subject covers a small part of each view
/// (a few per cent of the pixels), so the median and the median absolute deviation (MAD) of
/// the pooled differences describe the *noise* of the static scene (sensor noise, video
/// compression, flicker) and are not moved by the subject, however it looks. A threshold
/// `k` robust standard deviations above the noise then keeps the false-alarm rate of the
/// static scene fixed, and when nothing moves it leaves the mask empty (so the frame is
/// reported as "no foreground" instead of inventing one). Otsu's method, the alternative,
/// always splits the histogram in two: it needs a second mode (the subject), and on a
/// still view it cuts through the noise and finds speckle everywhere; with a small subject
/// (unbalanced classes) its threshold also drifts towards the large class. It is offered
/// for comparison; on the noise-free synthetic rodent the two give the same accuracy
/// (medians 8.2 / 7.4 / 16.5 mm against 6.9 / 6.6 / 18.5 mm with Otsu in arenas of
/// 500 / 1000 / 2000 mm). Both are floored by [`LocateOptions::min_threshold`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ThresholdMethod {
    /// `median + k * 1.4826 * MAD` of the pooled differences (1.4826 * MAD estimates the
    /// standard deviation of Gaussian noise).
    Noise {
        /// Robust standard deviations above the median noise.
        k: f64,
    },
    /// Otsu's threshold of the pooled difference histogram.
    Otsu,
}

/// Which 2D point of a view's foreground mask is its centre.
///
/// Measured on the synthetic rodent (2 sessions x 120 frames, 128 px, `compare_variants` in
/// `tests/locate.rs`), median errors in arenas of 500 / 1000 / 2000 mm: largest component
/// 8.2 / 7.4 / 16.5 mm, mask centroid 10.1 / 6.4 / 15.3 mm: no clear winner. The largest
/// component is the default because it ignores a second moving thing (a cable, a hand, a
/// reflection) instead of averaging it in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CentreMethod {
    /// The centroid (unweighted) of the largest 8-connected component after the opening.
    LargestComponent,
    /// The centroid of every mask pixel after the opening, weighted by its difference to
    /// the background.
    MaskCentroid,
}

/// Which foreground pixels are cast shadows (removed from the mask): darker than the
/// background by a factor in `[darkest, 1)` in every channel, with the same factor in all
/// channels up to `chroma` (a shadow dims the floor and keeps its colour; a subject has
/// its own colour). Without it the shadow on the floor pulls the centre down and sideways,
/// away from the light: the median error on the synthetic rodent is 27.6 / 17.9 mm without
/// it in arenas of 500 / 1000 mm, 8.2 / 7.4 mm with it. The test is photometric only, so it
/// cannot tell a shadow from a grey subject dimmer than a grey background: on the synthetic
/// person (grey clothes against grey walls) about 11 % of the body's pixels are taken for
/// shadow and the centre rises by about 100 mm (1.3 % of the 7.5 m room); switch it off
/// for such footage. A subject darker than `darkest` times the background is never taken
/// for a shadow (`darkest` 0.6 instead of 0.4 keeps the darkest synthetic shadows and
/// doubles the error in the 500 mm arena).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShadowModel {
    /// Darkest shadow, as a fraction of the background's brightness in each channel.
    pub darkest: f64,
    /// Largest spread (max - min) of the three per-channel ratios frame / background.
    pub chroma: f64,
}

impl Default for ShadowModel {
    fn default() -> Self {
        ShadowModel {
            darkest: 0.4,
            chroma: 0.05,
        }
    }
}

/// Settings of [`crate::locate_session`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocateOptions {
    /// Frames sampled evenly over the session for the per-pixel median background.
    pub background_frames: usize,
    /// Frames are box-downscaled so that their longest side is at most this many pixels
    /// before any foreground work (never enlarged).
    pub work_size: u32,
    /// How each view's threshold on `|frame - background|` is chosen.
    pub threshold: ThresholdMethod,
    /// Lowest threshold allowed, grey levels (0-255) of the largest channel difference.
    pub min_threshold: f64,
    /// Bring each frame's brightness to its background's, channel by channel, before they
    /// are compared, and the sampled frames to one another's before their median is taken
    /// ([`crate::light`]): auto-exposure, gain, flicker and drifting room light otherwise
    /// turn the whole static scene into foreground. Measured on the synthetic rodent with
    /// `bkind3d synth --arena 1000`'s default benchmark (8 sessions of 900 frames, light,
    /// sensor, motion and distractors as it makes them), the distance to the true joints'
    /// mean is 14.7 mm at the median and 27.9 mm at the 90th percentile of frames with it,
    /// 33.6 and 114.7 mm without (when 13 % of the frames found no subject and its size
    /// came out at half the body's).
    pub correct_light: bool,
    /// When no view finds the subject in a quarter or more of the sampled frames (it is
    /// resting inside the plain median), take each pixel's background from the frames in
    /// which the subject is elsewhere ([`crate::subject_free`]). Measured on the synthetic
    /// rodent walking for 100 frames and resting still for 140 (1000 mm arena,
    /// `tests/locate.rs`): the median distance to the true joints' mean is 6.6 mm while it
    /// walks and 6.0 mm while it rests with it, 185.0 and 170.9 mm without (the subject lost
    /// while it rests, and its resting place found instead while it walks). Sessions in which
    /// the subject is seen in most sampled frames get the plain median either way.
    pub subject_free_background: bool,
    /// Cast-shadow suppression (`None`: shadows count as foreground).
    pub shadows: Option<ShadowModel>,
    /// Radius, in work pixels, of the square structuring element of the morphological
    /// opening that removes speckle (0: no opening).
    pub opening_radius: u32,
    /// Restore the thin parts of the blobs that survive the opening (morphological
    /// reconstruction inside the thresholded mask): a tail, a limb. Speckle on its own
    /// stays removed.
    pub reconstruct: bool,
    /// Which point of the mask is the view's 2D centre.
    pub centre: CentreMethod,
    /// Smallest foreground (after the opening), in work pixels, that counts as the subject.
    pub min_area: usize,
    /// A view whose foreground covers more than this fraction of its image is rejected for
    /// that frame (a lighting change or a moved camera, not the subject).
    pub max_foreground_fraction: f64,
    /// Largest reprojection residual allowed for a view, as a fraction of the radius
    /// `sqrt(area / pi)` of its foreground: above it a view is dropped and the point
    /// triangulated again (while at least 2 views remain). The default 1.0 asks the 3D centre
    /// to reproject inside the disc of the view's foreground area; silhouette centroids of
    /// one body differ between views by a good part of that radius (0.5 dropped a view in
    /// half the frames of the synthetic person), a wrong blob by many radii.
    pub max_residual: f64,
    /// Window (frames of the processed sequence, odd) of the temporal median filter.
    pub median_window: usize,
    /// Window (frames of the processed sequence, odd) of the moving average that follows.
    pub mean_window: usize,
    /// Process every `frame_step`-th frame and interpolate the others.
    pub frame_step: usize,
    /// Percentile (0-100) of the per-frame subject size that the suggested cube covers.
    pub size_percentile: f64,
    /// Suggested cube side = `side_factor` x that percentile of the subject size.
    ///
    /// The size is the largest side of the foreground's bounding box back-projected at the
    /// subject's depth, median over views. That underestimates the 3D extent when the
    /// body's long axis points towards a camera or lies along the box's diagonal, and the
    /// localised centre is not the middle of the body (a tail or a raised arm puts one
    /// extremity further from it than the other), so a cube of side 1.0 x size centred on
    /// it cuts off the far extremity. Measured on the synthetic rodent (128 px, arenas of
    /// 500-2000 mm), the side that holds every joint is 1.33-1.36 x the frame's size at the
    /// median and 1.46-1.64 x at the 99th percentile of frames; the default 1.75 times the
    /// 95th percentile size leaves a margin for localisation error and other bodies. The
    /// synthetic tests check that the suggested cube holds every joint in at least 99 % of
    /// the frames.
    pub side_factor: f64,
}

impl Default for LocateOptions {
    fn default() -> Self {
        LocateOptions {
            background_frames: 32,
            work_size: 160,
            threshold: ThresholdMethod::Noise { k: 6.0 },
            min_threshold: 15.0,
            correct_light: true,
            subject_free_background: true,
            shadows: Some(ShadowModel::default()),
            opening_radius: 1,
            reconstruct: true,
            centre: CentreMethod::LargestComponent,
            min_area: 6,
            max_foreground_fraction: 0.5,
            max_residual: 1.0,
            median_window: 5,
            mean_window: 3,
            frame_step: 1,
            size_percentile: 95.0,
            side_factor: 1.75,
        }
    }
}

impl LocateOptions {
    /// Checks every setting; the error names the one that is out of range.
    pub fn validate(&self) -> Result<(), DataError> {
        let bad = |setting: &'static str, what: String| {
            Err(DataError::setting(setting, format!("locate: {what}")))
        };
        if self.background_frames < 3 {
            return bad(
                "background_frames",
                format!(
                    "background_frames must be at least 3 (a median needs several frames), got {}",
                    self.background_frames
                ),
            );
        }
        if self.work_size < 16 {
            return bad(
                "work_size",
                format!(
                    "work_size must be at least 16 pixels, got {}",
                    self.work_size
                ),
            );
        }
        if let ThresholdMethod::Noise { k } = self.threshold {
            if !(k.is_finite() && k > 0.0) {
                return bad(
                    "threshold",
                    format!("the noise threshold's k must be positive, got {k}"),
                );
            }
        }
        if !(self.min_threshold.is_finite() && (0.0..255.0).contains(&self.min_threshold)) {
            return bad(
                "min_threshold",
                format!(
                    "min_threshold must be in [0, 255), got {}",
                    self.min_threshold
                ),
            );
        }
        if let Some(shadows) = self.shadows {
            if !((0.0..1.0).contains(&shadows.darkest) && shadows.chroma >= 0.0) {
                return bad(
                    "shadows",
                    format!(
                        "shadows: darkest must be in [0, 1) and chroma at least 0, got {} and {}",
                        shadows.darkest, shadows.chroma
                    ),
                );
            }
        }
        if self.opening_radius > 8 {
            return bad(
                "opening_radius",
                format!(
                    "opening_radius must be at most 8 work pixels, got {}",
                    self.opening_radius
                ),
            );
        }
        if self.min_area == 0 {
            return bad("min_area", "min_area must be at least 1 pixel".into());
        }
        if !(self.max_foreground_fraction > 0.0 && self.max_foreground_fraction <= 1.0) {
            return bad(
                "max_foreground_fraction",
                format!(
                    "max_foreground_fraction must be in (0, 1], got {}",
                    self.max_foreground_fraction
                ),
            );
        }
        if !(self.max_residual.is_finite() && self.max_residual > 0.0) {
            return bad(
                "max_residual",
                format!("max_residual must be positive, got {}", self.max_residual),
            );
        }
        for (name, window) in [
            ("median_window", self.median_window),
            ("mean_window", self.mean_window),
        ] {
            if window == 0 || window % 2 == 0 {
                return bad(name, format!("{name} must be odd (1: off), got {window}"));
            }
        }
        if self.frame_step == 0 {
            return bad("frame_step", "frame_step must be at least 1".into());
        }
        if !(self.size_percentile.is_finite() && (0.0..=100.0).contains(&self.size_percentile)) {
            return bad(
                "size_percentile",
                format!(
                    "size_percentile must be in [0, 100], got {}",
                    self.size_percentile
                ),
            );
        }
        if !(self.side_factor.is_finite() && self.side_factor > 0.0) {
            return bad(
                "side_factor",
                format!("side_factor must be positive, got {}", self.side_factor),
            );
        }
        Ok(())
    }
}
