//! The baselines' tensor geometry against `geometry`, through distorted, non-square cameras
//! resized to the model input: the spatial soft-argmax lands on the cell centres of
//! `geometry::pixel`; the differentiable DLT finds the points `geometry::triangulate` finds
//! (exactly for exact detections, and for noisy ones no further from the truth), and its
//! gradient matches central finite differences; the depth lifting's unprojection inverts the
//! projection, and its depth maps start at the cube centre's depth.

use geometry::nalgebra::{Point2, Point3, Vector3};
use geometry::pixel::{normalized_to_pixel, pixel_to_normalized};
use geometry::triangulate::triangulate as geometry_triangulate;
use geometry::{intrinsics, Camera, Distortion, Rig};
use model::volume::cameras::CameraTensors;
use model::volume::depth::{depth_maps, unproject_points, DEPTH_RANGE};
use model::volume::project::project_points;
use model::volume::triangulate::{spatial_soft_argmax, triangulate, undistort};
use tch::{Device, Kind, Tensor};

const INPUT: u32 = 64;

fn rig() -> Rig {
    let look = |name: &str, size: [u32; 2], k: [f64; 4], from: [f64; 3], d: [f64; 5]| {
        let mut camera = Camera::look_at(
            name,
            size,
            intrinsics(k[0], k[1], k[2], k[3]),
            Point3::from(from),
            Point3::new(20.0, -10.0, 30.0),
            Vector3::z(),
        );
        camera.distortion = Distortion::Pinhole(d);
        camera
    };
    Rig::new(vec![
        look(
            "cam_1",
            [640, 480],
            [520.0, 505.0, 331.2, 228.7],
            [900.0, -700.0, 650.0],
            [-0.21, 0.06, 0.0012, -0.0009, 0.01],
        ),
        look(
            "cam_2",
            [1328, 1048],
            [1450.0, 1440.0, 660.0, 530.0],
            [-800.0, -600.0, 900.0],
            [0.12, -0.3, -0.001, 0.002, 0.0],
        ),
        look(
            "cam_3",
            [800, 800],
            [700.0, 700.0, 401.0, 398.0],
            [100.0, 1100.0, 500.0],
            [0.0; 5],
        ),
    ])
    .unwrap()
}

/// World points around the cube centre.
fn points() -> Vec<Point3<f64>> {
    vec![
        Point3::new(47.0, -23.0, 61.0),
        Point3::new(-80.0, 40.0, 10.0),
        Point3::new(15.0, 90.0, -35.0),
    ]
}

fn cams(rig: &Rig) -> CameraTensors {
    CameraTensors::from_rig(rig, INPUT, [10.0, 0.0, 20.0], 400.0, Device::Cpu)
        .unwrap()
        .to_kind(Kind::Double)
}

/// `[1, V, P, 2]` normalized coordinates of `points` in every resized camera, each moved by
/// `noise(view, point)` pixels.
fn detections(
    rig: &Rig,
    points: &[Point3<f64>],
    noise: impl Fn(usize, usize) -> [f64; 2],
) -> Tensor {
    let resized = rig.resized(INPUT, INPUT);
    let mut values = Vec::new();
    for (v, camera) in resized.cameras().iter().enumerate() {
        for (p, point) in points.iter().enumerate() {
            let pixel = camera.project(point).unwrap();
            let [dx, dy] = noise(v, p);
            values.push(pixel_to_normalized(pixel.x + dx, INPUT));
            values.push(pixel_to_normalized(pixel.y + dy, INPUT));
        }
    }
    Tensor::from_slice(&values).view([1, rig.len() as i64, points.len() as i64, 2])
}

/// `geometry::triangulate` of the detections (back to pixels of the resized cameras).
fn reference(rig: &Rig, detected: &Tensor, weights: &[f64]) -> Vec<Point3<f64>> {
    let resized = rig.resized(INPUT, INPUT);
    let cameras: Vec<&Camera> = resized.cameras().iter().collect();
    let count = detected.size()[2];
    (0..count)
        .map(|p| {
            let pixels: Vec<Point2<f64>> = (0..cameras.len() as i64)
                .map(|v| {
                    let at = |axis| detected.double_value(&[0, v, p, axis]);
                    Point2::new(
                        normalized_to_pixel(at(0), INPUT),
                        normalized_to_pixel(at(1), INPUT),
                    )
                })
                .collect();
            geometry_triangulate(&cameras, &pixels, weights).unwrap()
        })
        .collect()
}

fn point_of(tensor: &Tensor, p: i64) -> Point3<f64> {
    Point3::new(
        tensor.double_value(&[0, p, 0]),
        tensor.double_value(&[0, p, 1]),
        tensor.double_value(&[0, p, 2]),
    )
}

/// Weights `[1, V, P]`, one per view.
fn view_weights(weights: &[f64], count: usize) -> Tensor {
    let values: Vec<f64> = weights.iter().flat_map(|&w| vec![w; count]).collect();
    Tensor::from_slice(&values).view([1, weights.len() as i64, count as i64])
}

#[test]
fn undistortion_inverts_the_projection() {
    let rig = rig();
    let cams = cams(&rig);
    let resized = rig.resized(INPUT, INPUT);
    let ideal = undistort(&detections(&rig, &points(), |_, _| [0.0; 2]), &cams);
    for (v, camera) in resized.cameras().iter().enumerate() {
        for (p, point) in points().iter().enumerate() {
            let expected = camera.normalized_of(point).unwrap();
            for axis in 0..2 {
                let got = ideal.double_value(&[0, v as i64, p as i64, axis as i64]);
                assert!(
                    (got - expected[axis]).abs() < 1e-10,
                    "view {v} point {p}: {got} against {}",
                    expected[axis]
                );
            }
        }
    }
}

#[test]
fn exact_detections_triangulate_to_the_points_geometry_finds() {
    let rig = rig();
    let weights = [1.0, 0.4, 2.5];
    let detected = detections(&rig, &points(), |_, _| [0.0; 2]);
    let ours = triangulate(&detected, &view_weights(&weights, 3), &cams(&rig));
    assert_eq!(ours.size(), [1, 3, 3]);
    for (p, (truth, theirs)) in points()
        .iter()
        .zip(reference(&rig, &detected, &weights))
        .enumerate()
    {
        let got = point_of(&ours, p as i64);
        assert!(
            (got - truth).norm() < 1e-4,
            "point {p}: {got} against {truth}"
        );
        assert!(
            (got - theirs).norm() < 1e-4,
            "point {p}: {got} against geometry's {theirs}"
        );
    }
}

#[test]
fn noisy_detections_triangulate_close_to_geometry() {
    let rig = rig();
    let weights = [1.0, 0.6, 1.8];
    // Up to half a pixel of the 64 px input in each direction, different per view and point.
    let noise = |v: usize, p: usize| {
        let phase = (3 * v + 7 * p) as f64;
        [0.5 * phase.sin(), 0.5 * (1.7 * phase + 1.0).cos()]
    };
    let detected = detections(&rig, &points(), noise);
    let ours = triangulate(&detected, &view_weights(&weights, 3), &cams(&rig));
    for (p, (truth, theirs)) in points()
        .iter()
        .zip(reference(&rig, &detected, &weights))
        .enumerate()
    {
        let got = point_of(&ours, p as i64);
        let (ours, geometry) = ((got - truth).norm(), (theirs - truth).norm());
        assert!(
            geometry > 0.5,
            "the noise moves geometry's point ({geometry} mm)"
        );
        // The SVD's unit-norm constraint on the homogeneous point in mm weighs the equations
        // differently from the least squares of the point itself: here 0.1 to 4 mm apart,
        // and the least squares is the closer to the truth at every point.
        assert!(
            (got - theirs).norm() < geometry,
            "point {p}: {} mm from geometry's, which is {geometry} mm off",
            (got - theirs).norm()
        );
        assert!(
            ours <= geometry * 1.01,
            "point {p}: ours {ours} mm from the truth, geometry's {geometry} mm"
        );
    }
}

#[test]
fn a_zero_weight_drops_a_view() {
    let rig = rig();
    // cam_3's detections are far off; without it, the other two views are exact.
    let detected = detections(
        &rig,
        &points(),
        |v, _| if v == 2 { [9.0, -7.0] } else { [0.0; 2] },
    );
    let ours = triangulate(&detected, &view_weights(&[1.0, 1.0, 0.0], 3), &cams(&rig));
    for (p, truth) in points().iter().enumerate() {
        let got = point_of(&ours, p as i64);
        assert!(
            (got - truth).norm() < 1e-3,
            "point {p}: {got} against {truth}"
        );
    }
}

#[test]
fn the_gradient_matches_finite_differences() {
    let rig = rig();
    let cams = cams(&rig);
    let noise = |v: usize, p: usize| [0.3 * (v as f64 - p as f64), 0.2 * (p as f64)];
    let detected = detections(&rig, &points(), noise);
    let weights = view_weights(&[1.0, 0.7, 1.3], 3);
    // A fixed linear read-out of the points, so that every coordinate's gradient counts.
    let readout =
        Tensor::from_slice(&[0.3, -1.1, 0.8, 0.5, 0.2, -0.7, 1.4, -0.4, 0.9]).view([1, 3, 3]);
    let value = |d: &Tensor, w: &Tensor| (triangulate(d, w, &cams) * &readout).sum(Kind::Double);
    let d = detected.set_requires_grad(true);
    let w = weights.set_requires_grad(true);
    value(&d, &w).backward();
    let (gd, gw) = (d.grad(), w.grad());
    let h = 1e-6;
    // `tensor` with the entry at flat index `at` moved by `by`.
    let moved = |tensor: &Tensor, at: usize, by: f64| {
        let mut values = Vec::<f64>::try_from(tensor.detach().flatten(0, -1)).unwrap();
        values[at] += by;
        Tensor::from_slice(&values).view(tensor.size().as_slice())
    };
    let check = |gradient: &Tensor, index: &[i64], of_detections: bool| {
        let size = gradient.size();
        let at = flat(index, &size) as usize;
        let numeric = if of_detections {
            let (plus, minus) = (moved(&d, at, h), moved(&d, at, -h));
            value(&plus, &w.detach()) - value(&minus, &w.detach())
        } else {
            let (plus, minus) = (moved(&w, at, h), moved(&w, at, -h));
            value(&d.detach(), &plus) - value(&d.detach(), &minus)
        }
        .double_value(&[])
            / (2.0 * h);
        let analytic = gradient.double_value(index);
        assert!(
            (numeric - analytic).abs() < 1e-5 * (1.0 + analytic.abs()),
            "at {index:?}: finite differences {numeric}, autograd {analytic}"
        );
        analytic
    };
    let mut largest: f64 = 0.0;
    for v in 0..3 {
        for p in 0..3 {
            for axis in 0..2 {
                largest = largest.max(check(&gd, &[0, v, p, axis], true).abs());
            }
            check(&gw, &[0, v, p], false);
        }
    }
    assert!(
        largest > 1.0,
        "the detections move the points ({largest} mm per unit)"
    );
}

/// Flat index of `index` in a contiguous tensor of `size`.
fn flat(index: &[i64], size: &[i64]) -> i64 {
    index
        .iter()
        .zip(size)
        .fold(0, |flat, (&i, &extent)| flat * extent + i)
}

#[test]
fn the_spatial_soft_argmax_lands_on_cell_centres() {
    // [1, 1, 2, 4, 8]: keypoint 0 all but certain of cell (row 1, column 6); keypoint 1 flat.
    let maps = Tensor::zeros([1, 1, 2, 4, 8], (Kind::Double, Device::Cpu));
    let _ = maps.get(0).get(0).get(0).get(1).get(6).fill_(60.0);
    let found = spatial_soft_argmax(&maps);
    let at = |j: i64, axis: i64| found.points.double_value(&[0, 0, j, axis]);
    // Cell 6 of 8 spans [0.5, 0.75]; row 1 of 4 spans [-0.5, 0].
    assert!((at(0, 0) - 0.625).abs() < 1e-9, "{}", at(0, 0));
    assert!((at(0, 1) + 0.25).abs() < 1e-9, "{}", at(0, 1));
    assert!(at(1, 0).abs() < 1e-12 && at(1, 1).abs() < 1e-12);
    assert!((found.peak.double_value(&[0, 0, 0]) - 1.0).abs() < 1e-9);
    assert!((found.peak.double_value(&[0, 0, 1]) - 1.0 / 32.0).abs() < 1e-12);
    // The cell centre is the pixel centre's normalized coordinate: column 6 of 8 at stride 8
    // covers input pixels 48..56, centre 51.5.
    assert!((pixel_to_normalized(51.5, 64) - 0.625).abs() < 1e-12);
}

#[test]
fn the_depth_unprojection_inverts_the_projection() {
    let rig = rig();
    let cams = cams(&rig);
    let world: Vec<f64> = points().iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let world = Tensor::from_slice(&world).view([1, 3, 3]);
    let projection = project_points(&world, &cams);
    let back = unproject_points(&projection.normalized, &projection.depth, &cams);
    assert_eq!(back.size(), [1, 3, 3, 3]);
    for v in 0..3 {
        let error = (back.get(0).get(v) - world.get(0))
            .abs()
            .max()
            .double_value(&[]);
        assert!(error < 1e-8, "view {v}: {error} mm");
    }
}

#[test]
fn depth_maps_start_at_the_cube_centre_and_stay_in_range() {
    let rig = rig();
    let cams = cams(&rig);
    let raw = Tensor::from_slice(&[0.0, 40.0, -40.0]).view([1, 1, 1, 1, 3]);
    let raw = raw.expand([1, 3, 1, 1, 3], false);
    let maps = depth_maps(&raw, &cams);
    let resized = rig.resized(INPUT, INPUT);
    for (v, camera) in resized.cameras().iter().enumerate() {
        let centre = camera.to_camera(&Point3::new(10.0, 0.0, 20.0)).z;
        let at = |i: i64| maps.double_value(&[0, v as i64, 0, 0, i]);
        assert!(
            (at(0) - centre).abs() < 1e-9,
            "view {v}: {} against {centre}",
            at(0)
        );
        assert!((at(1) - centre * DEPTH_RANGE).abs() < 1e-6 * centre);
        assert!((at(2) - centre / DEPTH_RANGE).abs() < 1e-6 * centre);
    }
}
