//! Weighted DLT triangulation of one point seen by N >= 2 calibrated cameras, and the
//! reprojection errors of a 3D point.

use crate::Camera;
use nalgebra::{Dyn, OMatrix, Point2, Point3, U4};

/// The world point whose projections best fit the distorted `pixels`, one per camera.
///
/// Each pixel is undistorted into the ideal pinhole image first; view i then contributes
/// the rows `w_i (u P_3 - P_1)` and `w_i (v P_3 - P_2)` of the DLT system (P = K [R | t],
/// as OpenCV's `triangulatePoints`), solved by SVD. A weight of 0 drops a view.
/// `None` when the slices differ in length, fewer than two views have a positive finite
/// weight, an input is not finite, or the solution lies at infinity.
pub fn triangulate(
    cameras: &[&Camera],
    pixels: &[Point2<f64>],
    weights: &[f64],
) -> Option<Point3<f64>> {
    if cameras.len() != pixels.len() || cameras.len() != weights.len() {
        return None;
    }
    let views: Vec<usize> = (0..cameras.len())
        .filter(|&i| weights[i] > 0.0 && weights[i].is_finite())
        .collect();
    if views.len() < 2 {
        return None;
    }
    let mut a = OMatrix::<f64, Dyn, U4>::zeros(2 * views.len());
    for (row, &i) in views.iter().enumerate() {
        if !(pixels[i].x.is_finite() && pixels[i].y.is_finite()) {
            return None;
        }
        let ideal = cameras[i].undistort_pixel(&pixels[i]);
        let p = cameras[i].projection_matrix();
        let w = weights[i];
        for (k, coordinate) in [ideal.x, ideal.y].into_iter().enumerate() {
            let equation = (p.row(2) * coordinate - p.row(k)) * w;
            a.row_mut(2 * row + k).copy_from(&equation);
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let h = v_t.row(svd.singular_values.imin());
    let point = Point3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3]);
    (point.coords.iter().all(|x| x.is_finite())).then_some(point)
}

/// Distance in pixels between each camera's distorted projection of `point` and the
/// observed pixel; infinite where the point is behind that camera. One per pair of
/// `cameras` and `pixels` (the shorter length).
pub fn reprojection_errors(
    cameras: &[&Camera],
    pixels: &[Point2<f64>],
    point: &Point3<f64>,
) -> Vec<f64> {
    cameras
        .iter()
        .zip(pixels)
        .map(|(camera, pixel)| {
            camera
                .project(point)
                .map_or(f64::INFINITY, |p| (p - pixel).norm())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{intrinsics, Distortion};
    use nalgebra::Vector3;

    fn cameras() -> Vec<Camera> {
        (0..4)
            .map(|i| {
                let angle = i as f64 * 1.3;
                let mut c = Camera::look_at(
                    &format!("cam_{i}"),
                    [640, 480],
                    intrinsics(600.0, 605.0, 319.5, 239.5),
                    Point3::new(1500.0 * angle.cos(), 1500.0 * angle.sin(), 700.0),
                    Point3::new(0.0, 0.0, 100.0),
                    Vector3::z(),
                );
                c.distortion = Distortion::Pinhole([-0.15, 0.03, 0.0005, -0.0007, 0.0]);
                c
            })
            .collect()
    }

    #[test]
    fn noise_free_projections_triangulate_back() {
        let cams = cameras();
        let refs: Vec<&Camera> = cams.iter().collect();
        let truth = Point3::new(40.0, -70.0, 160.0);
        let pixels: Vec<_> = cams.iter().map(|c| c.project(&truth).unwrap()).collect();
        let point = triangulate(&refs, &pixels, &[1.0, 0.5, 2.0, 1.0]).unwrap();
        assert!((point - truth).norm() < 1e-8, "{point:?}");
        let errors = reprojection_errors(&refs, &pixels, &point);
        assert!(errors.iter().all(|&e| e < 1e-7), "{errors:?}");
    }

    #[test]
    fn a_zero_weight_drops_a_view() {
        let cams = cameras();
        let refs: Vec<&Camera> = cams.iter().collect();
        let truth = Point3::new(10.0, 20.0, 90.0);
        let mut pixels: Vec<_> = cams.iter().map(|c| c.project(&truth).unwrap()).collect();
        pixels[2] = Point2::new(5.0, 5.0);
        let point = triangulate(&refs, &pixels, &[1.0, 1.0, 0.0, 1.0]).unwrap();
        assert!((point - truth).norm() < 1e-8);
        assert!(reprojection_errors(&refs, &pixels, &point)[2] > 100.0);
    }

    #[test]
    fn too_few_views_or_bad_input_give_none() {
        let cams = cameras();
        let refs: Vec<&Camera> = cams.iter().collect();
        let pixels = vec![Point2::new(300.0, 200.0); 4];
        assert!(triangulate(&refs, &pixels, &[1.0, 0.0, 0.0, 0.0]).is_none());
        assert!(triangulate(&refs, &pixels[..3], &[1.0; 4]).is_none());
        let mut bad = pixels.clone();
        bad[1].x = f64::NAN;
        assert!(triangulate(&refs, &bad, &[1.0; 4]).is_none());
    }
}
