//! Property tests: triangulation inverts projection, resize / crop commute with projection,
//! Procrustes recovers similarities and never reflects, Rodrigues and anipose round-trip.

use geometry::align::{rigid_align, similarity_align, Similarity};
use geometry::calib::anipose;
use geometry::pixel::rescale_pixel;
use geometry::rotation::{matrix_to_rodrigues, rodrigues_to_matrix};
use geometry::triangulate::{reprojection_errors, triangulate};
use geometry::{intrinsics, Camera, Distortion, Rig};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use std::path::Path;

fn vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// A camera on a sphere of radius 1000..3000 around the origin, looking near it.
fn camera(name: &'static str) -> impl Strategy<Value = Camera> {
    (
        (0.0..std::f64::consts::TAU, 0.2..1.2f64, 1000.0..3000.0f64),
        vector(50.0),
        (300.0..2000.0f64, 0.9..1.1f64),
        (
            -0.3..0.1f64,
            -0.05..0.1f64,
            -0.002..0.002f64,
            -0.002..0.002f64,
        ),
    )
        .prop_map(
            move |((azimuth, elevation, distance), target, (f, aspect), (k1, k2, p1, p2))| {
                let eye = Point3::new(
                    distance * elevation.cos() * azimuth.cos(),
                    distance * elevation.cos() * azimuth.sin(),
                    distance * elevation.sin(),
                );
                let mut camera = Camera::look_at(
                    name,
                    [1280, 1024],
                    intrinsics(
                        f,
                        f * aspect,
                        639.5 + target.x * 0.1,
                        511.5 + target.y * 0.1,
                    ),
                    eye,
                    Point3::from(target),
                    Vector3::z(),
                );
                camera.distortion = Distortion::Pinhole([k1, k2, p1, p2, 0.0]);
                camera
            },
        )
}

fn rotation() -> impl Strategy<Value = nalgebra::Matrix3<f64>> {
    (vector(1.0), 0.0..std::f64::consts::PI).prop_filter_map("axis", |(axis, angle)| {
        (axis.norm() > 1e-3).then(|| rodrigues_to_matrix(&(axis.normalize() * angle)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn triangulating_noise_free_projections_recovers_the_point(
        cameras in (camera("a"), camera("b"), camera("c")),
        point in vector(150.0),
        weights in prop::array::uniform3(0.1..3.0f64),
    ) {
        let cameras = [cameras.0, cameras.1, cameras.2];
        let refs: Vec<&Camera> = cameras.iter().collect();
        let truth = Point3::from(point);
        let pixels: Vec<_> = cameras.iter().map(|c| c.project(&truth).unwrap()).collect();
        let found = triangulate(&refs, &pixels, &weights).unwrap();
        prop_assert!((found - truth).norm() < 1e-6, "{found:?} vs {truth:?}");
        let errors = reprojection_errors(&refs, &pixels, &found);
        prop_assert!(errors.iter().all(|&e| e < 1e-6), "{errors:?}");
    }

    #[test]
    fn resize_and_crop_commute_with_projection(
        camera in camera("a"),
        point in vector(150.0),
        (width, height) in (16u32..2000, 16u32..2000),
        (x0, y0, cw, ch) in (0u32..600, 0u32..500, 16u32..680, 16u32..524),
    ) {
        let truth = Point3::from(point);
        let p = camera.project(&truth).unwrap();
        let resized = camera.resized(width, height).project(&truth).unwrap();
        prop_assert!((resized.x - rescale_pixel(p.x, 1280, width)).abs() < 1e-9);
        prop_assert!((resized.y - rescale_pixel(p.y, 1024, height)).abs() < 1e-9);
        let cropped = camera.cropped(i64::from(x0) - 300, i64::from(y0) - 250, cw, ch);
        prop_assert_eq!(cropped.size, [cw, ch]);
        let q = cropped.project(&truth).unwrap();
        let (ox, oy) = (x0 as f64 - 300.0, y0 as f64 - 250.0);
        prop_assert!((q.x - (p.x - ox)).abs() < 1e-9 && (q.y - (p.y - oy)).abs() < 1e-9);
        let undistorted = camera.resized(width, height).project_undistorted(&truth).unwrap();
        let ideal = camera.project_undistorted(&truth).unwrap();
        prop_assert!((undistorted.x - rescale_pixel(ideal.x, 1280, width)).abs() < 1e-9);
    }

    #[test]
    fn procrustes_recovers_a_known_similarity(
        cloud in prop::collection::vec(vector(100.0), 4..30),
        rotation in rotation(),
        scale in 0.05..20.0f64,
        translation in vector(1000.0),
    ) {
        let source: Vec<Point3<f64>> = cloud.into_iter().map(Point3::from).collect();
        let spread = source.iter().map(|p| (p - source[0]).norm()).fold(0.0, f64::max);
        prop_assume!(spread > 1.0);
        // Keep clouds that are not nearly collinear, where the rotation is determined.
        let centred: Vec<_> = source.iter().map(|p| p - source[0]).collect();
        let plane = centred.iter().flat_map(|a| centred.iter().map(move |b| a.cross(b).norm())).fold(0.0, f64::max);
        prop_assume!(plane > 1e-2 * spread * spread);
        let truth = Similarity { scale, rotation, translation };
        let target: Vec<_> = source.iter().map(|p| truth.apply(p)).collect();
        let fit = similarity_align(&source, &target).unwrap();
        prop_assert!((fit.scale - scale).abs() < 1e-9 * scale);
        prop_assert!((fit.rotation - rotation).amax() < 1e-8);
        prop_assert!(source.iter().zip(&target).all(|(s, t)| (fit.apply(s) - t).norm() < 1e-7 * (1.0 + t.coords.norm())));
        let rigid_target: Vec<_> = source.iter().map(|p| Point3::from(rotation * p.coords + translation)).collect();
        let rigid = rigid_align(&source, &rigid_target).unwrap();
        prop_assert!((rigid.rotation - rotation).amax() < 1e-8 && rigid.scale == 1.0);
    }

    #[test]
    fn alignment_never_returns_a_reflection(
        source in prop::collection::vec(vector(100.0), 3..20),
        target in prop::collection::vec(vector(100.0), 20),
    ) {
        let source: Vec<Point3<f64>> = source.into_iter().map(Point3::from).collect();
        let target: Vec<Point3<f64>> = target[..source.len()].iter().map(|v| Point3::new(-v.x, v.y, v.z)).collect();
        if let Some(fit) = similarity_align(&source, &target) {
            prop_assert!((fit.rotation.determinant() - 1.0).abs() < 1e-9);
            prop_assert!((fit.rotation.transpose() * fit.rotation - nalgebra::Matrix3::identity()).amax() < 1e-9);
        }
        let rigid = rigid_align(&source, &target).unwrap();
        prop_assert!((rigid.rotation.determinant() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn rodrigues_round_trips(axis in vector(1.0), angle in 0.0..std::f64::consts::PI - 1e-6) {
        prop_assume!(axis.norm() > 1e-3);
        let v = axis.normalize() * angle;
        let back = matrix_to_rodrigues(&rodrigues_to_matrix(&v));
        prop_assert!((back - v).norm() < 1e-9);
    }

    #[test]
    fn anipose_text_round_trips(a in camera("cam_2"), b in camera("cam_10"), fisheye in prop::array::uniform4(-0.1..0.1f64)) {
        let mut b = b;
        b.distortion = Distortion::Fisheye(fisheye);
        let rig = Rig::new(vec![b, a]).unwrap();
        let back = anipose::from_toml_str(&anipose::to_toml_string(&rig), Path::new("x.toml")).unwrap();
        prop_assert_eq!(back.names(), vec!["cam_2", "cam_10"]);
        for (x, y) in rig.cameras().iter().zip(back.cameras()) {
            prop_assert_eq!((x.size, x.k, x.distortion, x.t), (y.size, y.k, y.distortion, y.t));
            prop_assert!((x.r - y.r).amax() < 1e-14);
        }
    }
}
