//! Projection, distortion, undistortion, Rodrigues and triangulation against OpenCV's
//! answers (tests/fixtures/opencv_vectors.json, made by tools/gen_geometry_fixtures.py).

use geometry::rotation::{matrix_to_rodrigues, rodrigues_to_matrix};
use geometry::triangulate::triangulate;
use geometry::{Camera, Distortion};
use nalgebra::{Matrix3, Point2, Point3, Vector3};
use serde::Deserialize;

#[derive(Deserialize)]
struct CameraJson {
    name: String,
    size: [u32; 2],
    k: [[f64; 3]; 3],
    distortion: Vec<f64>,
    fisheye: bool,
    rvec: [f64; 3],
    t: [f64; 3],
}

#[derive(Deserialize)]
struct ProjectionCase {
    camera: CameraJson,
    points: Vec<[f64; 3]>,
    distorted: Vec<[f64; 2]>,
    ideal: Vec<[f64; 2]>,
    undistorted: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct RodriguesCase {
    rvec: [f64; 3],
    matrix: [[f64; 3]; 3],
    back: [f64; 3],
}

#[derive(Deserialize)]
struct TriangulationCase {
    truth: [f64; 3],
    distorted: Vec<[f64; 2]>,
    opencv_two_view: [f64; 3],
    weights: Vec<f64>,
    weighted_dlt: [f64; 3],
}

#[derive(Deserialize)]
struct Triangulation {
    cameras: Vec<CameraJson>,
    cases: Vec<TriangulationCase>,
}

#[derive(Deserialize)]
struct Vectors {
    projection: Vec<ProjectionCase>,
    rodrigues: Vec<RodriguesCase>,
    triangulation: Triangulation,
}

fn vectors() -> Vectors {
    let text = include_str!("fixtures/opencv_vectors.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| rows[i][j])
}

fn camera(json: &CameraJson) -> Camera {
    let distortion = if json.fisheye {
        Distortion::Fisheye(json.distortion.clone().try_into().expect("4 coefficients"))
    } else {
        Distortion::pinhole_from_slice(&json.distortion).expect("5 coefficients")
    };
    Camera {
        name: json.name.clone(),
        size: json.size,
        k: matrix(&json.k),
        distortion,
        r: rodrigues_to_matrix(&Vector3::from(json.rvec)),
        t: Vector3::from(json.t),
    }
}

/// |a - b| <= 1e-6 relative to the larger magnitude (absolute below 1).
fn assert_close(a: &[f64], b: &[f64], what: &str) {
    for (x, y) in a.iter().zip(b) {
        let scale = x.abs().max(y.abs()).max(1.0);
        assert!((x - y).abs() <= 1e-6 * scale, "{what}: {a:?} vs {b:?}");
    }
}

#[test]
fn projection_with_and_without_distortion_matches_opencv() {
    for case in vectors().projection {
        let camera = camera(&case.camera);
        assert!(camera.validate().is_ok());
        for ((point, distorted), ideal) in case.points.iter().zip(&case.distorted).zip(&case.ideal)
        {
            let world = Point3::from(*point);
            let p = camera.project(&world).expect("in front");
            assert_close(&[p.x, p.y], distorted, &camera.name);
            let q = camera.project_undistorted(&world).expect("in front");
            assert_close(&[q.x, q.y], ideal, &camera.name);
        }
    }
}

#[test]
fn undistortion_matches_converged_opencv() {
    for case in vectors().projection {
        let camera = camera(&case.camera);
        for (distorted, undistorted) in case.distorted.iter().zip(&case.undistorted) {
            let u = camera.undistort_pixel(&Point2::from(*distorted));
            assert_close(&[u.x, u.y], undistorted, &camera.name);
        }
    }
}

#[test]
fn points_near_the_image_edges_round_trip() {
    for case in vectors().projection {
        let camera = camera(&case.camera);
        let (w, h) = (camera.width() as f64, camera.height() as f64);
        let edge = case
            .ideal
            .iter()
            .filter(|p| p[0] <= 0.0 || p[1] <= 0.0 || p[0] >= w - 1.0 || p[1] >= h - 1.0)
            .count();
        assert!(edge >= 16, "{}: only {edge} edge points", camera.name);
        for distorted in &case.distorted {
            let pixel = Point2::from(*distorted);
            let n = camera.undistort_to_normalized(&pixel);
            let back = camera.normalized_to_image(camera.distortion.distort(n));
            assert!(
                (back - pixel).norm() < 1e-9,
                "{}: {pixel} -> {back}",
                camera.name
            );
        }
    }
}

#[test]
fn rodrigues_matches_opencv_both_ways() {
    for case in vectors().rodrigues {
        let m = rodrigues_to_matrix(&Vector3::from(case.rvec));
        assert!((m - matrix(&case.matrix)).amax() < 1e-12, "{:?}", case.rvec);
        let v = matrix_to_rodrigues(&matrix(&case.matrix));
        // cv::Rodrigues rounds rotations below 1e-5 rad to zero; we keep them exactly.
        let expected = if Vector3::from(case.rvec).norm() < 1e-5 {
            assert_eq!(case.back, [0.0; 3]);
            case.rvec
        } else {
            case.back
        };
        assert_close(v.as_slice(), &expected, "matrix_to_rodrigues");
        assert!(
            (v - Vector3::from(expected)).norm() < 1e-9,
            "{v:?} vs {expected:?}"
        );
    }
}

#[test]
fn two_view_triangulation_matches_opencv_and_n_view_matches_numpy() {
    let triangulation = vectors().triangulation;
    let cameras: Vec<Camera> = triangulation.cameras.iter().map(camera).collect();
    let all: Vec<&Camera> = cameras.iter().collect();
    for case in &triangulation.cases {
        let pixels: Vec<Point2<f64>> = case.distorted.iter().map(|p| Point2::from(*p)).collect();
        let two = triangulate(&all[..2], &pixels[..2], &[1.0, 1.0]).expect("two views");
        assert_close(two.coords.as_slice(), &case.opencv_two_view, "two views");
        let weighted = triangulate(&all, &pixels, &case.weights).expect("four views");
        assert_close(weighted.coords.as_slice(), &case.weighted_dlt, "weighted");
        // 0.7 px noise: within a few mm of the truth at 1.6 m.
        assert!((weighted - Point3::from(case.truth)).norm() < 5.0);
    }
}
