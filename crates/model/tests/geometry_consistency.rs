//! A known 3D point lands on the same normalized coordinate through the unprojection grid,
//! the keypoint projection and the edge renderer, for distorted, non-square cameras resized
//! to the square model input; a single hot voxel soft-argmaxes to its centre; bad rigs fail.

use geometry::nalgebra::{Point3, Vector3};
use geometry::pixel::pixel_to_normalized;
use geometry::{intrinsics, Camera, Distortion, Rig};
use model::volume::cameras::CameraTensors;
use model::volume::edges::{edge_maps, point_maps};
use model::volume::project::project_points;
use model::volume::softargmax::soft_argmax;
use model::volume::unproject::{unproject, VoxelGrid};
use model::ModelError;
use tch::{Device, Kind, Tensor};

const INPUT: u32 = 64;

fn rig() -> Rig {
    let mut a = Camera::look_at(
        "cam_1",
        [640, 480],
        intrinsics(520.0, 505.0, 331.2, 228.7),
        Point3::new(900.0, -700.0, 650.0),
        Point3::new(30.0, 10.0, 40.0),
        Vector3::z(),
    );
    a.distortion = Distortion::Pinhole([-0.21, 0.06, 0.0012, -0.0009, 0.01]);
    let mut b = Camera::look_at(
        "cam_2",
        [1328, 1048],
        intrinsics(1450.0, 1440.0, 660.0, 530.0),
        Point3::new(-800.0, -600.0, 900.0),
        Point3::new(0.0, 0.0, 0.0),
        Vector3::z(),
    );
    b.distortion = Distortion::Pinhole([0.12, -0.3, -0.001, 0.002, 0.0]);
    Rig::new(vec![a, b]).unwrap()
}

fn point() -> Point3<f64> {
    Point3::new(47.0, -23.0, 61.0)
}

/// The normalized coordinates of `point()` in every resized camera, from `geometry` only.
fn expected(rig: &Rig) -> Vec<[f64; 2]> {
    rig.resized(INPUT, INPUT)
        .cameras()
        .iter()
        .map(|c| {
            let p = c.project(&point()).unwrap();
            [
                pixel_to_normalized(p.x, INPUT),
                pixel_to_normalized(p.y, INPUT),
            ]
        })
        .collect()
}

fn cams(rig: &Rig, centre: [f64; 3], side: f64) -> CameraTensors {
    CameraTensors::from_rig(rig, INPUT, centre, side, Device::Cpu)
        .unwrap()
        .to_kind(Kind::Double)
}

#[test]
fn keypoint_projection_matches_geometry() {
    let rig = rig();
    let cams = cams(&rig, [0.0; 3], 1000.0);
    let p = point();
    let world = Tensor::from_slice(&[p.x, p.y, p.z]).view([1, 1, 3]);
    let projected = project_points(&world, &cams).normalized;
    for (v, e) in expected(&rig).iter().enumerate() {
        for (axis, want) in e.iter().enumerate() {
            let got = projected.double_value(&[0, v as i64, 0, axis as i64]);
            assert!(
                (got - want).abs() < 1e-9,
                "view {v} axis {axis}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn unprojection_samples_quarter_resolution_heatmap_at_the_projection() {
    let rig = rig();
    // Odd B: the middle voxel's centre is the cube centre, placed on the point.
    let side = 5;
    let p = point();
    let cams = cams(&rig, [p.x, p.y, p.z], 200.0);
    let grid = VoxelGrid::new(&cams, side);
    // Heatmap at 1/4 of the input whose channels hold the normalized x and y of each pixel
    // centre (geometry::pixel at the heatmap's own size): bilinear sampling of this linear
    // field returns the sampling coordinate itself.
    let h = (INPUT / 4) as i64;
    let coords: Vec<f64> = (0..h)
        .map(|i| pixel_to_normalized(i as f64, h as u32))
        .collect();
    let axis = Tensor::from_slice(&coords);
    let xs = axis.view([1, h]).expand([h, h], false);
    let ys = axis.view([h, 1]).expand([h, h], false);
    let map = Tensor::stack(&[xs, ys], 0)
        .unsqueeze(0)
        .unsqueeze(0)
        .repeat([1, 2, 1, 1, 1]);
    let volume = unproject(&map, &grid);
    let middle = (side / 2) as i64;
    for (v, e) in expected(&rig).iter().enumerate() {
        assert_eq!(
            grid.mask
                .double_value(&[0, v as i64, (middle * 5 + middle) * 5 + middle]),
            1.0
        );
        for c in 0..2 {
            let got = volume.double_value(&[0, v as i64, c, middle, middle, middle]);
            assert!(
                (got - e[c as usize]).abs() < 1e-9,
                "view {v} channel {c}: {got} vs {}",
                e[c as usize]
            );
        }
    }
}

/// Intensity-weighted centroid of a `[h, w]` map in pixels (OpenCV convention).
fn centroid_pixels(map: &Tensor) -> [f64; 2] {
    let size = map.size();
    let total = map.sum(Kind::Double).double_value(&[]);
    let xs = Tensor::arange(size[1], (Kind::Double, Device::Cpu)).view([1, size[1]]);
    let ys = Tensor::arange(size[0], (Kind::Double, Device::Cpu)).view([size[0], 1]);
    [
        (map * xs).sum(Kind::Double).double_value(&[]) / total,
        (map * ys).sum(Kind::Double).double_value(&[]) / total,
    ]
}

#[test]
fn edge_renderer_draws_at_the_projection() {
    let rig = rig();
    let cams = cams(&rig, [0.0; 3], 1000.0);
    let p = point();
    let world = Tensor::from_slice(&[p.x, p.y, p.z]).view([1, 1, 3]);
    // A zero-length segment (both ends at the projected point) and a blob, at full and
    // quarter resolution: their centroids are the point's pixel in that grid.
    let projection = project_points(&world, &cams);
    let projected = projection.normalized;
    let seen = projection.drawn;
    assert_eq!(
        seen.all().int64_value(&[]),
        1,
        "every camera sees the point"
    );
    let ends = projected.repeat([1, 1, 2, 1]);
    let both_seen = seen.repeat([1, 1, 2]);
    let weights = Tensor::from_slice(&[1.0f64]);
    for extent in [INPUT as i64, INPUT as i64 / 4] {
        // sigma of 1.5 pixels: the sampled Gaussian's centroid is exact to ~1e-9.
        let variance = (3.0 / extent as f64).powi(2);
        let edges = edge_maps(
            &ends,
            &both_seen,
            &[(0, 1)],
            &weights,
            (extent, extent),
            variance,
        );
        let blobs = point_maps(&projected, &seen, (extent, extent), variance);
        for (v, e) in expected(&rig).iter().enumerate() {
            for map in [
                edges.get(0).get(v as i64).get(0),
                blobs.get(0).get(v as i64).get(0),
            ] {
                let [cx, cy] = centroid_pixels(&map);
                let got = [
                    pixel_to_normalized(cx, extent as u32),
                    pixel_to_normalized(cy, extent as u32),
                ];
                for axis in 0..2 {
                    assert!(
                        (got[axis] - e[axis]).abs() < 1e-6,
                        "extent {extent} view {v}: {got:?} vs {e:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn edge_map_equals_brute_force_point_to_segment_distance() {
    let keypoints = Tensor::from_slice(&[-0.6, -0.2, 0.5, 0.4, 0.1, -0.7]).view([1, 1, 3, 2]);
    let pairs = [(0, 1), (0, 2), (1, 2)];
    let weights = Tensor::from_slice(&[0.9, 0.4, 1.7]);
    let (h, w, variance) = (9i64, 12i64, 0.05);
    let seen = Tensor::ones([1, 1, 3], (Kind::Bool, Device::Cpu));
    let map = edge_maps(&keypoints, &seen, &pairs, &weights, (h, w), variance);
    let k = |j: usize, a: usize| keypoints.double_value(&[0, 0, j as i64, a as i64]);
    for y in 0..h {
        for x in 0..w {
            let px = pixel_to_normalized(x as f64, w as u32);
            let py = pixel_to_normalized(y as f64, h as u32);
            let best = pairs
                .iter()
                .enumerate()
                .map(|(i, &(m, n))| {
                    let (ax, ay, bx, by) = (k(m, 0), k(m, 1), k(n, 0), k(n, 1));
                    let (dx, dy) = (bx - ax, by - ay);
                    let t =
                        (((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                    let d2 = (px - ax - t * dx).powi(2) + (py - ay - t * dy).powi(2);
                    weights.double_value(&[i as i64]) * (-d2 / (2.0 * variance)).exp()
                })
                .fold(f64::MIN, f64::max);
            let got = map.double_value(&[0, 0, 0, y, x]);
            assert!(
                (got - best).abs() < 1e-12,
                "pixel ({x}, {y}): {got} vs {best}"
            );
        }
    }
}

#[test]
fn single_hot_voxel_soft_argmaxes_to_its_centre() {
    let rig = rig();
    let centre = [12.0, -40.0, 75.0];
    let side_len = 600.0;
    let cams = cams(&rig, centre, side_len);
    let b = 6usize;
    let (ix, iy, iz) = (1i64, 4i64, 5i64);
    let volume = Tensor::zeros(
        [1, 2, b as i64, b as i64, b as i64],
        (Kind::Double, Device::Cpu),
    );
    let _ = volume.get(0).get(1).get(ix).get(iy).get(iz).fill_(200.0);
    let _ = volume.get(0).get(0).get(3).get(0).get(2).fill_(200.0);
    let located = soft_argmax(&volume, &cams.voxel_centres(b), 1.0);
    let coordinate =
        |axis: usize, i: i64| centre[axis] + side_len * ((i as f64 + 0.5) / b as f64 - 0.5);
    for (j, idx) in [(0, [3, 0, 2]), (1, [ix, iy, iz])] {
        for (axis, &i) in idx.iter().enumerate() {
            let got = located.points.double_value(&[0, j, axis as i64]);
            let want = coordinate(axis, i);
            assert!(
                (got - want).abs() < 1e-9,
                "keypoint {j} axis {axis}: {got} vs {want}"
            );
        }
        assert!((located.peak.double_value(&[0, j]) - 1.0).abs() < 1e-9);
    }
}

#[test]
fn voxels_behind_a_camera_are_masked() {
    let rig = rig();
    let camera = &rig.cameras()[0];
    // A cube around the camera centre: half of it is behind the camera.
    let c = camera.centre();
    let cams = cams(&rig, [c.x, c.y, c.z], 100.0);
    let grid = VoxelGrid::new(&cams, 4);
    let seen = grid.mask.get(0).get(0).sum(Kind::Double).double_value(&[]);
    assert!(
        seen < 32.0,
        "{seen} of 64 voxels around the camera counted as seen"
    );
}

#[test]
fn cube_that_no_camera_sees_is_an_error() {
    // Above and behind both cameras.
    let result = CameraTensors::from_rig(&rig(), INPUT, [0.0, -5000.0, 5000.0], 100.0, Device::Cpu);
    assert!(
        matches!(result, Err(ModelError::CubeNotVisible { .. })),
        "{result:?}"
    );
    let visible = CameraTensors::from_rig(&rig(), INPUT, [0.0; 3], 400.0, Device::Cpu).unwrap();
    let fractions = visible.check_cube_visibility().unwrap();
    assert!(fractions.iter().all(|&f| f > 0.5), "{fractions:?}");
}

#[test]
fn nan_in_a_camera_matrix_is_an_error_naming_the_camera() {
    let mut cameras = rig().cameras().to_vec();
    cameras[1].k[(0, 2)] = f64::NAN;
    let bad = Rig::new(cameras).unwrap();
    let err = CameraTensors::from_rig(&bad, INPUT, [0.0; 3], 400.0, Device::Cpu).unwrap_err();
    assert!(err.to_string().contains("cam_2"), "{err}");
    let mut cameras = rig().cameras().to_vec();
    cameras[0].distortion = Distortion::Fisheye([0.1, 0.0, 0.0, 0.0]);
    let fisheye = Rig::new(cameras).unwrap();
    let err = CameraTensors::from_rig(&fisheye, INPUT, [0.0; 3], 400.0, Device::Cpu).unwrap_err();
    assert!(err.to_string().contains("fisheye"), "{err}");
}

#[test]
fn a_batch_of_two_calibrations_projects_each_sample_with_its_own() {
    let first = rig();
    // Another rig: the same cameras moved and with other intrinsics.
    let moved: Vec<Camera> = first
        .cameras()
        .iter()
        .map(|c| {
            let mut c = c.clone();
            c.t += Vector3::new(35.0, -20.0, 60.0);
            c.k[(0, 0)] *= 0.9;
            c.k[(1, 2)] += 12.0;
            c
        })
        .collect();
    let second = Rig::new(moved).unwrap();
    let (a, b) = (
        cams(&first, [0.0; 3], 1000.0),
        cams(&second, [40.0, 5.0, 0.0], 1000.0),
    );
    let both = CameraTensors::cat(&[&a, &b]).unwrap();
    assert_eq!(both.sample_count(), 2);
    let p = point();
    let world = Tensor::from_slice(&[p.x, p.y, p.z, p.x, p.y, p.z]).view([2, 1, 3]);
    let projected = project_points(&world, &both).normalized;
    for (sample, rig) in [(0i64, &first), (1, &second)] {
        for (v, e) in expected(rig).iter().enumerate() {
            for (axis, want) in e.iter().enumerate() {
                let got = projected.double_value(&[sample, v as i64, 0, axis as i64]);
                assert!(
                    (got - want).abs() < 1e-9,
                    "sample {sample} view {v}: {got} vs {want}"
                );
            }
        }
    }
    // Each sample's voxel centres sit in its own cube.
    let centres = both.voxel_centres(3);
    assert_eq!(centres.size(), [2, 27, 3]);
    let middle = |s: i64, axis: i64| centres.double_value(&[s, 13, axis]);
    assert_eq!([middle(0, 0), middle(1, 0), middle(1, 1)], [0.0, 40.0, 5.0]);
    // A set of cameras of other views, size or cube side does not join.
    let other_side = cams(&first, [0.0; 3], 500.0);
    assert!(CameraTensors::cat(&[&a, &other_side]).is_err());
    assert!(a.expand_to(3).unwrap().sample_count() == 3);
    assert!(both.expand_to(3).is_err());
}
