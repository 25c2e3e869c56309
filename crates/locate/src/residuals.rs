//! Per-camera calibration residuals without labels. In frames where the localiser sees the
//! subject, each view's 2D centre is compared with the projection of the centre
//! triangulated from the *other* views, so that a camera that is off cannot pull the point
//! towards its own ray. A camera whose calibration is off (a principal point, a small
//! rotation or translation) shows a constant offset: the per-axis median of its residual
//! vectors. The silhouette's centre is not exactly the projection of the body's 3D centre,
//! so an exact rig leaves a small residual too; [`CameraCheck::is_off`] weighs a camera's
//! offset against the other cameras' as well as in pixels.

use crate::background::Background;
use crate::foreground::ViewDetection;
use crate::options::LocateOptions;
use crate::size::{median, percentile};
use crate::triangulation::triangulate_frame;
use data::dataset::Session;
use data::DataError;
use geometry::Camera;
use nalgebra::Point3;

/// One measurement in one view: where the other views put the subject's centre, and where
/// this view saw it (full-resolution pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// The projection of the centre triangulated from the other views.
    pub predicted: [f64; 2],
    /// This view's own 2D centre of the subject.
    pub seen: [f64; 2],
}

impl Residual {
    /// `seen - predicted`, pixels.
    pub fn vector(&self) -> [f64; 2] {
        [
            self.seen[0] - self.predicted[0],
            self.seen[1] - self.predicted[1],
        ]
    }
}

/// The 2D centre of a detection that can be trusted as a correspondence: seen (confidence
/// above 0) and away from the image border (a cut silhouette's centre is pulled inwards).
pub fn trusted_centre(detection: Option<&ViewDetection>) -> Option<[f64; 2]> {
    detection
        .filter(|d| d.confidence > 0.0 && !d.touches_border)
        .map(|d| d.centre)
}

/// The residuals of every view (rig order) in one frame: a view gets one when it saw the
/// subject away from the image border and at least two other views, none of them in
/// `excluded`, triangulate a centre.
pub fn frame_residuals(
    cameras: &[Camera],
    detections: &[Option<ViewDetection>],
    excluded: &[usize],
    options: &LocateOptions,
) -> Vec<Option<Residual>> {
    (0..detections.len())
        .map(|view| {
            let seen = trusted_centre(detections[view].as_ref())?;
            let others: Vec<Option<ViewDetection>> = detections
                .iter()
                .enumerate()
                .map(|(i, d)| d.clone().filter(|_| i != view && !excluded.contains(&i)))
                .collect();
            let point = triangulate_frame(cameras, &others, options)?.point;
            let predicted = cameras
                .get(view)?
                .project(&Point3::new(point[0], point[1], point[2]))?;
            Some(Residual {
                predicted: [predicted.x, predicted.y],
                seen,
            })
        })
        .collect()
}

/// What the localiser saw of one session: its cameras and, per measured frame, every
/// view's detection.
#[derive(Clone, Debug)]
pub struct Observations {
    /// The session's cameras (rig order).
    pub cameras: Vec<Camera>,
    /// Per measured frame, one detection per camera (`None`: nothing seen).
    pub frames: Vec<Vec<Option<ViewDetection>>>,
}

/// The localiser's detections in every view of `session` over `frames`, with the session's
/// backgrounds; `progress(done, total)` follows the frames.
pub fn observe_session(
    session: &Session,
    backgrounds: &[Background],
    frames: &[usize],
    options: &LocateOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Observations, DataError> {
    let mut seen = Vec::with_capacity(frames.len());
    for (done, &t) in frames.iter().enumerate() {
        seen.push(crate::measure_frame(session, backgrounds, options, t)?.0);
        progress(done + 1, frames.len());
    }
    Ok(Observations {
        cameras: session.rig.cameras().to_vec(),
        frames: seen,
    })
}

/// When a camera counts as off: its offset is at least `min_px` pixels and at least
/// `factor` times the median offset of the cameras not found off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffLimits {
    /// Smallest offset that is ever called off, pixels.
    pub min_px: f64,
    /// How many times the others' median offset an offset must be.
    pub factor: f64,
}

/// The check of a rig: one summary per camera, and the cameras found off.
#[derive(Clone, Debug, PartialEq)]
pub struct RigCheck {
    /// Per camera (rig order): its residuals against the cameras not found off.
    pub cameras: Vec<CameraCheck>,
    /// Rig indices of the cameras found off, worst first.
    pub off: Vec<usize>,
    /// Per camera (rig order), its residuals.
    pub residuals: Vec<Vec<Residual>>,
}

/// Checks the rig seen in `sessions` (the same cameras, by rig index, in each): per camera
/// the residuals of its centres against the other cameras' triangulation. Each round, every
/// camera is weighed against the others as they are when it is left out of their
/// triangulations; the one that stands out most (`limits`) is found off and left out from
/// then on. Rounds go on until none stands out or two cameras are left, so that one bad
/// camera neither hides itself nor makes its neighbours look bad.
pub fn check_rig(
    sessions: &[Observations],
    options: &LocateOptions,
    limits: OffLimits,
) -> RigCheck {
    let names: Vec<String> = sessions
        .first()
        .map(|s| s.cameras.iter().map(|c| c.name.clone()).collect())
        .unwrap_or_default();
    let summaries = |residuals: &[Vec<Residual>]| -> Vec<CameraCheck> {
        names
            .iter()
            .zip(residuals)
            .map(|(name, r)| CameraCheck::of(name, r))
            .collect()
    };
    let mut off: Vec<usize> = Vec::new();
    while names.len() - off.len() > 2 {
        let mut worst: Option<(usize, f64)> = None;
        for candidate in (0..names.len()).filter(|i| !off.contains(i)) {
            let mut without = off.clone();
            without.push(candidate);
            let cameras = summaries(&all_residuals(sessions, names.len(), &without, options));
            let others: Vec<&CameraCheck> = (0..names.len())
                .filter(|j| !without.contains(j))
                .map(|j| &cameras[j])
                .collect();
            let own = &cameras[candidate];
            if own.is_off(&others, limits) {
                let ratio = own.offset_length_px / typical_offset(&others).max(f64::MIN_POSITIVE);
                if worst.is_none_or(|(_, r)| ratio > r) {
                    worst = Some((candidate, ratio));
                }
            }
        }
        match worst {
            Some((camera, _)) => off.push(camera),
            None => break,
        }
    }
    let residuals = all_residuals(sessions, names.len(), &off, options);
    RigCheck {
        cameras: summaries(&residuals),
        off,
        residuals,
    }
}

/// The median offset length of `cameras` (0 without any).
fn typical_offset(cameras: &[&CameraCheck]) -> f64 {
    let mut lengths: Vec<f64> = cameras
        .iter()
        .map(|c| c.offset_length_px)
        .filter(|v| v.is_finite())
        .collect();
    median(&mut lengths).unwrap_or(0.0)
}

fn all_residuals(
    sessions: &[Observations],
    views: usize,
    excluded: &[usize],
    options: &LocateOptions,
) -> Vec<Vec<Residual>> {
    let mut per_view = vec![Vec::new(); views];
    for session in sessions {
        for detections in &session.frames {
            let residuals = frame_residuals(&session.cameras, detections, excluded, options);
            for (view, residual) in residuals.into_iter().enumerate().take(views) {
                per_view[view].extend(residual);
            }
        }
    }
    per_view
}

/// How many uncertainties an offset must be to count.
pub const SURE: f64 = 3.0;

/// One camera's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraCheck {
    /// The camera's name.
    pub camera: String,
    /// Frames with a residual.
    pub frames: usize,
    /// Median length of the residual vectors, pixels (`NaN` without any).
    pub median_px: f64,
    /// 90th percentile of their lengths, pixels.
    pub p90_px: f64,
    /// The constant part: per-axis median of the vectors, pixels (what the camera's image
    /// would have to move by to agree with the others).
    pub offset_px: [f64; 2],
    /// The offset's length, pixels.
    pub offset_length_px: f64,
    /// The offset's uncertainty, pixels: the standard error of a median (1.25 sigma /
    /// sqrt(n), sigma from the median absolute deviation of each axis), both axes together.
    /// An offset within a few of these may be the scatter of the centres, not the camera.
    pub uncertainty_px: f64,
}

impl CameraCheck {
    /// The summary of `residuals` of camera `camera`.
    pub fn of(camera: &str, residuals: &[Residual]) -> CameraCheck {
        let mut lengths: Vec<f64> = residuals
            .iter()
            .map(|r| r.vector()[0].hypot(r.vector()[1]))
            .collect();
        let axis = |a: usize| {
            let mut values: Vec<f64> = residuals.iter().map(|r| r.vector()[a]).collect();
            median(&mut values).unwrap_or(f64::NAN)
        };
        let offset_px = [axis(0), axis(1)];
        let spread = |a: usize| {
            let mut deviations: Vec<f64> = residuals
                .iter()
                .map(|r| (r.vector()[a] - offset_px[a]).abs())
                .collect();
            1.4826 * median(&mut deviations).unwrap_or(f64::NAN)
        };
        let n = residuals.len().max(1) as f64;
        let uncertainty_px = 1.2533 * spread(0).hypot(spread(1)) / n.sqrt();
        CameraCheck {
            camera: camera.to_string(),
            frames: residuals.len(),
            median_px: median(&mut lengths.clone()).unwrap_or(f64::NAN),
            p90_px: percentile(&mut lengths, 90.0).unwrap_or(f64::NAN),
            offset_px,
            offset_length_px: offset_px[0].hypot(offset_px[1]),
            uncertainty_px,
        }
    }

    /// Whether this camera is off against `others` ([`OffLimits`]; an exact rig's offsets,
    /// left by the silhouette's centre not being the body's, are alike across cameras), its
    /// offset beyond [`SURE`] times its uncertainty.
    pub fn is_off(&self, others: &[&CameraCheck], limits: OffLimits) -> bool {
        self.offset_length_px >= limits.min_px
            && self.offset_length_px >= limits.factor * typical_offset(others)
            && self.offset_length_px >= SURE * self.uncertainty_px
    }

    /// Whether the offset is at least `min_px` and [`SURE`] uncertainties: not the scatter
    /// of the centres (though, when other cameras have one too, maybe the localiser's).
    pub fn is_significant(&self, min_px: f64) -> bool {
        self.offset_length_px >= min_px && self.offset_length_px >= SURE * self.uncertainty_px
    }

    /// Whether the centres scatter too much for an offset of `min_px` to be told from the
    /// scatter ([`SURE`] uncertainties above it).
    pub fn is_inconclusive(&self, min_px: f64) -> bool {
        // An unknown (NaN) uncertainty cannot tell either.
        SURE * self.uncertainty_px > min_px || self.uncertainty_px.is_nan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::intrinsics;
    use nalgebra::Vector3;

    fn ring() -> Vec<Camera> {
        let k = intrinsics(100.0, 100.0, 63.5, 63.5);
        (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2;
                let eye = Point3::new(800.0 * a.cos(), 800.0 * a.sin(), 600.0);
                Camera::look_at(
                    &format!("cam_{i}"),
                    [128, 128],
                    k,
                    eye,
                    Point3::origin(),
                    Vector3::z(),
                )
            })
            .collect()
    }

    fn seen_at(camera: &Camera, point: [f64; 3], shift: [f64; 2]) -> Option<ViewDetection> {
        let p = camera.project(&Point3::new(point[0], point[1], point[2]))?;
        let centre = [p.x + shift[0], p.y + shift[1]];
        Some(ViewDetection {
            centre,
            area: 100.0,
            bbox: [
                centre[0] - 5.0,
                centre[1] - 5.0,
                centre[0] + 5.0,
                centre[1] + 5.0,
            ],
            confidence: 1.0,
            touches_border: false,
        })
    }

    const LIMITS: OffLimits = OffLimits {
        min_px: 2.0,
        factor: 2.0,
    };

    /// Three frames of the subject at known points, seen by every camera of `ring()`, view
    /// `shifted` displaced by `shift` pixels.
    fn observations(shifted: usize, shift: [f64; 2]) -> Observations {
        let cameras = ring();
        let points = [[0.0, 0.0, 50.0], [120.0, -80.0, 40.0], [-60.0, 90.0, 70.0]];
        let frames = points
            .iter()
            .map(|&point| {
                cameras
                    .iter()
                    .enumerate()
                    .map(|(i, c)| seen_at(c, point, if i == shifted { shift } else { [0.0; 2] }))
                    .collect()
            })
            .collect();
        Observations { cameras, frames }
    }

    #[test]
    fn a_shifted_view_is_found_and_shows_its_shift_while_the_others_are_clean() {
        let check = check_rig(
            &[observations(2, [4.0, -3.0])],
            &LocateOptions::default(),
            LIMITS,
        );
        assert_eq!(check.off, [2]);
        // The shifted view, seen from the three exact ones: exactly its shift.
        let shifted = &check.cameras[2];
        assert_eq!(shifted.frames, 3);
        assert!((shifted.offset_px[0] - 4.0).abs() < 1e-6, "{shifted:?}");
        assert!((shifted.offset_px[1] + 3.0).abs() < 1e-6, "{shifted:?}");
        assert!((shifted.offset_length_px - 5.0).abs() < 1e-6);
        // The others, triangulated without it: exact.
        for i in [0, 1, 3] {
            assert!(
                check.cameras[i].offset_length_px < 1e-6,
                "{:?}",
                check.cameras[i]
            );
        }
    }

    #[test]
    fn an_exact_rig_has_no_camera_off() {
        let check = check_rig(
            &[observations(0, [0.0; 2])],
            &LocateOptions::default(),
            LIMITS,
        );
        assert!(check.off.is_empty(), "{check:?}");
        assert!(check
            .cameras
            .iter()
            .all(|c| c.median_px < 1e-6 && c.frames == 3));
    }

    #[test]
    fn a_view_at_the_border_or_without_two_others_gets_no_residual() {
        let cameras = ring();
        let options = LocateOptions::default();
        let point = [0.0, 0.0, 50.0];
        let mut detections: Vec<Option<ViewDetection>> = cameras
            .iter()
            .map(|c| seen_at(c, point, [0.0; 2]))
            .collect();
        detections[0].as_mut().unwrap().touches_border = true;
        detections[1] = None;
        let residuals = frame_residuals(&cameras, &detections, &[], &options);
        assert_eq!(residuals[0], None);
        assert_eq!(residuals[1], None);
        // View 0 touches the border, so it has no residual of its own, but it still helps
        // triangulate: views 2 and 3 each have two others.
        let r = residuals[2].unwrap().vector();
        assert!(r[0].hypot(r[1]) < 1e-6, "{r:?}");
        assert!(residuals[3].is_some());
        // Leaving view 0 out as well leaves views 2 and 3 one other each: no residual.
        let residuals = frame_residuals(&cameras, &detections, &[0], &options);
        assert!(residuals.iter().all(Option::is_none), "{residuals:?}");
    }

    #[test]
    fn offsets_alike_across_cameras_are_not_off() {
        let check = |offset: f64| CameraCheck {
            camera: "c".into(),
            frames: 10,
            median_px: offset,
            p90_px: offset,
            offset_px: [offset, 0.0],
            offset_length_px: offset,
            uncertainty_px: 0.1,
        };
        let (a, b, c) = (check(3.0), check(3.5), check(2.8));
        assert!(!check(3.2).is_off(&[&a, &b, &c], LIMITS));
        assert!(check(7.0).is_off(&[&a, &b, &c], LIMITS));
        // Under the pixel floor, however alone.
        let tiny = [check(0.1), check(0.1), check(0.1)];
        assert!(!check(1.5).is_off(&tiny.iter().collect::<Vec<_>>(), LIMITS));
        // Alone and large, but within the scatter of its centres.
        let scattered = CameraCheck {
            uncertainty_px: 3.0,
            ..check(7.0)
        };
        assert!(!scattered.is_off(&[&a, &b, &c], LIMITS));
        assert!(scattered.is_inconclusive(2.0) && !check(7.0).is_inconclusive(2.0));
        assert!(!scattered.is_significant(2.0) && check(7.0).is_significant(2.0));
        assert!(CameraCheck {
            uncertainty_px: 3.0,
            ..check(30.0)
        }
        .is_significant(2.0));
    }
}
