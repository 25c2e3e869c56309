//! The subject's 3D centre in one frame: weighted DLT triangulation of the views' 2D
//! centres, dropping the worst view while its reprojection residual is too large for its
//! foreground size, and the subject's size back-projected at that depth.

use super::foreground::ViewDetection;
use super::options::LocateOptions;
use geometry::triangulate::{reprojection_errors, triangulate};
use geometry::Camera;
use nalgebra::{Point2, Point3};

/// The triangulated centre of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangulated {
    /// World point.
    pub point: [f64; 3],
    /// The views (rig indices) it was triangulated from, at least 2.
    pub views: Vec<usize>,
    /// Reprojection residual in each of those views, full-resolution pixels.
    pub residuals: Vec<f64>,
    /// Sum of the used views' confidences over the number of views of the rig, in [0, 1].
    pub confidence: f64,
    /// The subject's size in world units: per used view the largest side of the foreground's
    /// bounding box times depth / focal length, median over the views.
    pub size: f64,
}

/// Triangulates the 2D centres of `detections` (one per camera of `cameras`; `None` = no
/// foreground). View `i` is weighted by `confidence_i / radius_i` (a centre's uncertainty
/// grows with the blob's size, `radius = sqrt(area / pi)`). While the largest ratio
/// residual / radius exceeds `options.max_residual`, one view is dropped and the point
/// triangulated again: the view whose removal leaves the smallest largest ratio
/// (leave-one-out). Dropping the view with the largest residual instead is fooled by a
/// wrong centre that drags the DLT point towards its own ray, leaving the correct views with
/// the larger residuals. `None` when fewer than 2 views are usable, or when the last two
/// disagree.
pub fn triangulate_frame(
    cameras: &[Camera],
    detections: &[Option<ViewDetection>],
    options: &LocateOptions,
) -> Option<Triangulated> {
    let mut used: Vec<usize> = detections
        .iter()
        .enumerate()
        .filter(|(i, d)| *i < cameras.len() && d.as_ref().is_some_and(|d| d.confidence > 0.0))
        .map(|(i, _)| i)
        .collect();
    loop {
        if used.len() < 2 {
            return None;
        }
        let fit = fit_views(cameras, detections, &used);
        if let Some(fit) = fit.as_ref().filter(|f| f.worst <= options.max_residual) {
            let chosen: Vec<&ViewDetection> = used
                .iter()
                .filter_map(|&i| detections[i].as_ref())
                .collect();
            let cams: Vec<&Camera> = used.iter().map(|&i| &cameras[i]).collect();
            let confidence =
                chosen.iter().map(|d| d.confidence).sum::<f64>() / cameras.len().max(1) as f64;
            return Some(Triangulated {
                point: [fit.point.x, fit.point.y, fit.point.z],
                size: size_at(&cams, &chosen, &fit.point),
                views: used,
                residuals: fit.residuals.clone(),
                confidence: confidence.clamp(0.0, 1.0),
            });
        }
        if used.len() <= 2 {
            return None;
        }
        let without = |drop: usize| {
            let rest: Vec<usize> = used.iter().copied().filter(|&v| v != drop).collect();
            fit_views(cameras, detections, &rest).map_or(f64::INFINITY, |f| f.worst)
        };
        let (best, _) = used.iter().map(|&v| (v, without(v))).fold(
            (used[0], f64::INFINITY),
            |best, (v, worst)| {
                if worst < best.1 {
                    (v, worst)
                } else {
                    best
                }
            },
        );
        used.retain(|&v| v != best);
    }
}

/// A weighted DLT fit of some views.
struct Fit {
    point: Point3<f64>,
    /// Per view, pixels.
    residuals: Vec<f64>,
    /// Largest residual / radius ratio (infinite when the point is behind a camera).
    worst: f64,
}

/// Triangulates the views `used` (each with a detection) and measures their residuals.
fn fit_views(
    cameras: &[Camera],
    detections: &[Option<ViewDetection>],
    used: &[usize],
) -> Option<Fit> {
    let chosen: Vec<&ViewDetection> = used
        .iter()
        .filter_map(|&i| detections[i].as_ref())
        .collect();
    let cams: Vec<&Camera> = used.iter().map(|&i| &cameras[i]).collect();
    let pixels: Vec<Point2<f64>> = chosen
        .iter()
        .map(|d| Point2::new(d.centre[0], d.centre[1]))
        .collect();
    let radii: Vec<f64> = chosen.iter().map(|d| d.radius().max(1.0)).collect();
    let weights: Vec<f64> = chosen
        .iter()
        .zip(&radii)
        .map(|(d, r)| d.confidence / r)
        .collect();
    let point = triangulate(&cams, &pixels, &weights)?;
    let residuals = reprojection_errors(&cams, &pixels, &point);
    let worst = residuals
        .iter()
        .zip(&radii)
        .map(|(e, r)| if e.is_nan() { f64::INFINITY } else { e / r })
        .fold(0.0, f64::max);
    Some(Fit {
        point,
        residuals,
        worst,
    })
}

/// Median over the views of the foreground's largest bounding-box side back-projected at the
/// depth of `point` (world units).
fn size_at(cameras: &[&Camera], detections: &[&ViewDetection], point: &Point3<f64>) -> f64 {
    let mut sizes: Vec<f64> = cameras
        .iter()
        .zip(detections)
        .filter_map(|(camera, d)| {
            let depth = camera.to_camera(point).z;
            let [w, h] = d.extent();
            let (fx, fy) = (camera.k[(0, 0)], camera.k[(1, 1)]);
            let size = (w * depth / fx).max(h * depth / fy);
            (size.is_finite() && size > 0.0).then_some(size)
        })
        .collect();
    super::size::median(&mut sizes).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::intrinsics;
    use nalgebra::Vector3;

    fn cameras() -> Vec<Camera> {
        (0..4)
            .map(|i| {
                let angle = i as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
                Camera::look_at(
                    &format!("cam_{i}"),
                    [128, 128],
                    intrinsics(100.0, 100.0, 63.5, 63.5),
                    Point3::new(900.0 * angle.cos(), 900.0 * angle.sin(), 900.0),
                    Point3::new(0.0, 0.0, 0.0),
                    Vector3::z(),
                )
            })
            .collect()
    }

    fn seen(camera: &Camera, p: &Point3<f64>, radius: f64) -> Option<ViewDetection> {
        let c = camera.project(p)?;
        Some(ViewDetection {
            centre: [c.x, c.y],
            area: std::f64::consts::PI * radius * radius,
            bbox: [c.x - radius, c.y - radius, c.x + radius, c.y + radius],
            confidence: 1.0,
            touches_border: false,
        })
    }

    #[test]
    fn a_wrong_view_is_dropped_and_the_rest_agree() {
        let cams = cameras();
        let truth = Point3::new(40.0, -30.0, 50.0);
        let mut detections: Vec<_> = cams.iter().map(|c| seen(c, &truth, 5.0)).collect();
        detections[2].as_mut().unwrap().centre[0] += 30.0;
        let options = LocateOptions::default();
        let t = triangulate_frame(&cams, &detections, &options).unwrap();
        assert_eq!(t.views, vec![0, 1, 3]);
        let error = (Point3::from(t.point) - truth).norm();
        assert!(error < 1e-6, "{error}");
        assert!((t.confidence - 0.75).abs() < 1e-12);
        // A 10-pixel box at this depth: 10 * depth / 100.
        let depth = cams[0].to_camera(&truth).z;
        assert!(
            (t.size - 10.0 * depth / 100.0).abs() / t.size < 0.05,
            "{}",
            t.size
        );
    }

    #[test]
    fn one_view_or_two_disagreeing_views_give_nothing() {
        let cams = cameras();
        let truth = Point3::new(0.0, 0.0, 50.0);
        let mut detections: Vec<_> = cams.iter().map(|c| seen(c, &truth, 5.0)).collect();
        detections[1] = None;
        detections[2] = None;
        // Move view 3's centre across the epipolar line of view 0's centre.
        let (_, ray) = cams[0].ray(&cams[0].project(&truth).unwrap());
        let a = cams[3].project(&truth).unwrap();
        let b = cams[3].project(&(truth + ray * 50.0)).unwrap();
        let along = (b - a).normalize();
        let centre = &mut detections[3].as_mut().unwrap().centre;
        centre[0] -= 40.0 * along.y;
        centre[1] += 40.0 * along.x;
        assert!(triangulate_frame(&cams, &detections, &LocateOptions::default()).is_none());
        detections[3] = None;
        assert!(triangulate_frame(&cams, &detections, &LocateOptions::default()).is_none());
    }
}
