//! Keypoints that have no image in a camera (behind it, as happens when a room-sized cube
//! encloses the cameras, or beyond its distortion's valid radius) draw no edge in that view
//! and pass no gradient through it: checked with a camera inside the cube, by autograd and by
//! finite differences, and through a whole training step. A keypoint in front of the camera
//! but just outside its image still draws, so that its edges can pull it back into view.

use geometry::nalgebra::{Point3, Vector3};
use geometry::{intrinsics, Camera, Distortion, Rig};
use model::loss::{LossState, Losses};
use model::network::{Bkind3d, FramePair};
use model::volume::cameras::CameraTensors;
use model::volume::edges::{edge_maps, keypoint_pairs, point_maps};
use model::volume::project::project_points;
use preset::Preset;
use tch::{nn, Device, Kind, Tensor};

/// A camera at (100, 0, 0), inside a 1000-unit cube at the origin, looking along +x (away
/// from the cube centre), with distortion.
fn inside_camera() -> Camera {
    let mut camera = Camera::look_at(
        "inside",
        [64, 64],
        intrinsics(50.0, 50.0, 31.5, 31.5),
        Point3::new(100.0, 0.0, 0.0),
        Point3::new(400.0, 0.0, 0.0),
        Vector3::z(),
    );
    camera.distortion = Distortion::Pinhole([-0.1, 0.02, 0.001, -0.001, 0.0]);
    camera
}

fn outside_camera(name: &str, at: Point3<f64>) -> Camera {
    Camera::look_at(
        name,
        [64, 64],
        intrinsics(40.0, 40.0, 31.5, 31.5),
        at,
        Point3::origin(),
        Vector3::z(),
    )
}

fn cams(cameras: Vec<Camera>) -> CameraTensors {
    let rig = Rig::new(cameras).unwrap();
    CameraTensors::from_rig(&rig, 64, [0.0; 3], 1000.0, Device::Cpu)
        .unwrap()
        .to_kind(Kind::Double)
}

/// Points A, B in front of the inside camera (+x), C behind it (-x), `[1, 3, 3]`.
fn points() -> Tensor {
    Tensor::from_slice(&[300.0, 40.0, -30.0, 350.0, -60.0, 50.0, -200.0, 30.0, 20.0])
        .view([1, 3, 3])
        .to_kind(Kind::Double)
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Sum of the edge maps (4 scales' worth of one grid) times fixed pixel weights.
fn drawn(points: &Tensor, cams: &CameraTensors, weights: &Tensor) -> Tensor {
    let projection = project_points(points, cams);
    let edge_weights = Tensor::from_slice(&[1.2, 0.7, 0.9]).to_kind(Kind::Double);
    let map = edge_maps(
        &projection.normalized,
        &projection.drawn,
        &PAIRS,
        &edge_weights,
        (16, 16),
        0.01,
    );
    (map * weights).sum(Kind::Double)
}

#[test]
fn a_point_behind_the_camera_draws_no_edge_and_gets_no_gradient() {
    let cams = cams(vec![inside_camera()]);
    let projection = project_points(&points(), &cams);
    let draws: Vec<bool> = Vec::try_from(projection.drawn.flatten(0, -1)).unwrap();
    let valid: Vec<bool> = Vec::try_from(projection.valid.flatten(0, -1)).unwrap();
    assert_eq!(draws, [true, true, false]);
    assert_eq!(valid, [true, true, false], "C is behind the camera");
    let finite = projection.normalized.isfinite().all().int64_value(&[]);
    assert_eq!(finite, 1);

    // The map is the one of the pair A-B alone: C's two pairs draw nothing.
    let edge_weights = Tensor::from_slice(&[1.2, 0.7, 0.9]).to_kind(Kind::Double);
    let all = edge_maps(
        &projection.normalized,
        &projection.drawn,
        &PAIRS,
        &edge_weights,
        (16, 16),
        0.01,
    );
    let alone = edge_maps(
        &projection.normalized.narrow(2, 0, 2),
        &projection.drawn.narrow(2, 0, 2),
        &[(0, 1)],
        &edge_weights.narrow(0, 0, 1),
        (16, 16),
        0.01,
    );
    assert!(all.allclose(&alone, 0.0, 0.0, false), "C draws an edge");
    assert!(alone.max().double_value(&[]) > 1.0, "A-B is drawn");

    // Autograd: the gradient reaching C is exactly zero (and finite); A and B get one.
    tch::manual_seed(1);
    let weights = Tensor::rand([1, 1, 1, 16, 16], (Kind::Double, Device::Cpu));
    let input = points().set_requires_grad(true);
    drawn(&input, &cams, &weights).backward();
    let gradient = input.grad();
    assert_eq!(gradient.isfinite().all().int64_value(&[]), 1);
    let norm = |j: i64| {
        gradient
            .get(0)
            .get(j)
            .abs()
            .sum(Kind::Double)
            .double_value(&[])
    };
    assert_eq!(norm(2), 0.0, "gradient through the point behind the camera");
    assert!(norm(0) > 0.0 && norm(1) > 0.0);

    // Finite differences agree: moving C (behind the camera) changes nothing.
    for axis in 0..3 {
        let moved = |delta: f64| {
            let p = points();
            let _ = p.get(0).get(2).get(axis).g_add_scalar_(delta);
            drawn(&p, &cams, &weights).double_value(&[])
        };
        assert_eq!(moved(1.0), moved(-1.0), "axis {axis}");
    }
}

#[test]
fn points_on_the_camera_plane_or_beyond_the_distortion_radius_are_masked_with_finite_gradients() {
    let cams = cams(vec![inside_camera()]);
    // D on the camera's plane (depth 0), E just behind it, F in front but far outside the
    // image (beyond the monotonic distortion radius), G in front and inside.
    let p = Tensor::from_slice(&[
        100.0, 50.0, 0.0, 99.999, 10.0, 10.0, 100.5, 300.0, 0.0, 400.0, 10.0, 5.0,
    ])
    .view([1, 4, 3])
    .to_kind(Kind::Double)
    .set_requires_grad(true);
    let projection = project_points(&p, &cams);
    let draws: Vec<bool> = Vec::try_from(projection.drawn.flatten(0, -1)).unwrap();
    assert_eq!(draws, [false, false, false, true]);
    let pairs = keypoint_pairs(4);
    let edge_weights = Tensor::ones([6], (Kind::Double, Device::Cpu));
    let edges = edge_maps(
        &projection.normalized,
        &projection.drawn,
        &pairs,
        &edge_weights,
        (8, 8),
        0.1,
    );
    assert_eq!(edges.abs().max().double_value(&[]), 0.0, "only G is seen");
    let blobs = point_maps(&projection.normalized, &projection.drawn, (8, 8), 0.1);
    (projection.normalized.sum(Kind::Double) + blobs.sum(Kind::Double)).backward();
    let gradient = p.grad();
    assert_eq!(gradient.isfinite().all().int64_value(&[]), 1);
    for j in 0..2 {
        let g = gradient
            .get(0)
            .get(j)
            .abs()
            .sum(Kind::Double)
            .double_value(&[]);
        assert_eq!(g, 0.0, "point {j}");
    }
    let g = gradient
        .get(0)
        .get(3)
        .abs()
        .sum(Kind::Double)
        .double_value(&[]);
    assert!(g > 0.0);
}

#[test]
fn a_point_just_outside_the_image_still_draws_its_edge_and_gets_a_gradient() {
    let cams = cams(vec![inside_camera()]);
    // G in front and inside the image, H in front, a little beyond its right-hand edge.
    let p = Tensor::from_slice(&[400.0, 10.0, 5.0, 300.0, 160.0, 0.0])
        .view([1, 2, 3])
        .to_kind(Kind::Double)
        .set_requires_grad(true);
    let projection = project_points(&p, &cams);
    let h: Vec<f64> = Vec::try_from(projection.normalized.get(0).get(0).get(1)).unwrap();
    let beyond = h.iter().map(|c| c.abs()).fold(0.0, f64::max);
    assert!(
        beyond > 1.0 && beyond < 2.0,
        "H at {h:?} is just outside the image"
    );
    let draws: Vec<bool> = Vec::try_from(projection.drawn.flatten(0, -1)).unwrap();
    assert_eq!(draws, [true, true]);
    // The segment G-H is drawn exactly as with no mask at all.
    let weights = Tensor::from_slice(&[1.0f64]);
    let draw = |mask: &Tensor| {
        edge_maps(
            &projection.normalized,
            mask,
            &[(0, 1)],
            &weights,
            (16, 16),
            0.01,
        )
    };
    let edge = draw(&projection.drawn);
    let unmasked = draw(&projection.drawn.ones_like());
    assert!(edge.allclose(&unmasked, 0.0, 0.0, false));
    assert!(
        edge.max().double_value(&[]) > 0.9,
        "the segment crosses the image"
    );
    edge.sum(Kind::Double).backward();
    let gradient = p.grad().get(0).get(1).abs().sum(Kind::Double);
    assert!(gradient.double_value(&[]) > 0.0, "H gets a gradient");
}

#[test]
fn a_training_step_with_a_camera_inside_the_cube_has_finite_gradients() {
    // The smoke network on a rig of two outside cameras and the inside one (the
    // keypoints start near the cube centre, behind the inside camera).
    let preset = Preset::resolve("smoke", None, &["model.edge_init=\"normal\"".into()]).unwrap();
    let config = &preset.model;
    let rig = Rig::new(vec![
        inside_camera(),
        outside_camera("a", Point3::new(0.0, -1500.0, 800.0)),
        outside_camera("b", Point3::new(-1400.0, 700.0, 900.0)),
    ])
    .unwrap();
    let cams = CameraTensors::from_rig(&rig, 32, [0.0; 3], 1000.0, Device::Cpu).unwrap();
    tch::manual_seed(0);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = Bkind3d::new(&vs.root(), config);
    let frames_t = Tensor::rand([1, 3, 3, 32, 32], (Kind::Float, Device::Cpu));
    let frames_tk = Tensor::rand([1, 3, 3, 32, 32], (Kind::Float, Device::Cpu));
    let pair = FramePair {
        t: &frames_t,
        tk: &frames_tk,
        cams_t: &cams,
        cams_tk: &cams,
    };
    let out = net.forward_train(&pair).unwrap();
    let view = cams.names.iter().position(|n| n == "inside").unwrap() as i64;
    let inside_view: Vec<bool> =
        Vec::try_from(out.t.drawn.get(0).get(view).flatten(0, -1)).unwrap();
    assert!(
        inside_view.iter().all(|&v| !v),
        "the keypoints start behind the inside camera: {inside_view:?}"
    );
    let losses = Losses::new(&preset.loss, Device::Cpu).unwrap();
    let mut state = LossState::new(config.pairs(), config.keypoints);
    let terms = losses.compute(&out, &frames_t, &frames_tk, None, true, 1.0, &mut state);
    assert!(terms.total.double_value(&[]).is_finite());
    net.backward(&out, &terms.total);
    for (name, variable) in vs.trainable_variables().iter().enumerate() {
        let grad = variable.grad();
        if grad.defined() {
            assert_eq!(grad.isfinite().all().int64_value(&[]), 1, "variable {name}");
        }
    }
}
