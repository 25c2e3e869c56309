//! Finite-difference checks (float64) of the autograd gradients of the differentiable
//! geometry and target: unprojection + view aggregation, soft-argmax, projection, edge maps,
//! point maps and the SSIM structure target.

use geometry::nalgebra::{Point3, Vector3};
use geometry::{intrinsics, Camera, Distortion, Rig};
use model::loss::ssim::structure_target;
use model::volume::cameras::CameraTensors;
use model::volume::edges::{edge_maps, point_maps};
use model::volume::project::project_points;
use model::volume::softargmax::soft_argmax;
use model::volume::unproject::{aggregate_views, unproject, VoxelGrid};
use tch::{Device, Kind, Tensor};

const STEP: f64 = 1e-6;

fn random(shape: &[i64], seed: i64) -> Tensor {
    tch::manual_seed(seed);
    Tensor::rand(shape, (Kind::Double, Device::Cpu))
}

/// Compares d loss / d x from autograd with central differences for every entry of `x`.
fn check(name: &str, x: &Tensor, loss: impl Fn(&Tensor) -> Tensor) {
    let input = x.detach().set_requires_grad(true);
    let value = loss(&input);
    let analytic = Tensor::run_backward(&[value], &[&input], false, false).remove(0);
    let flat = x.detach().flatten(0, -1);
    let count = flat.size()[0];
    let mut worst = 0.0f64;
    for i in 0..count {
        let shifted = |delta: f64| {
            let probe = flat.copy();
            let _ = probe.get(i).g_add_scalar_(delta);
            tch::no_grad(|| loss(&probe.view_as(x)).double_value(&[]))
        };
        let numeric = (shifted(STEP) - shifted(-STEP)) / (2.0 * STEP);
        let exact = analytic.flatten(0, -1).double_value(&[i]);
        let error = (numeric - exact).abs() / (1.0 + exact.abs());
        worst = worst.max(error);
    }
    assert!(
        worst < 1e-6,
        "{name}: worst relative gradient error {worst:e}"
    );
    let norm = analytic.abs().sum(Kind::Double).double_value(&[]);
    assert!(
        norm > 1e-6,
        "{name}: gradient is zero, the check proves nothing"
    );
}

fn cams() -> CameraTensors {
    let mut a = Camera::look_at(
        "a",
        [320, 240],
        intrinsics(300.0, 310.0, 160.0, 118.0),
        Point3::new(4.0, -3.0, 2.5),
        Point3::origin(),
        Vector3::z(),
    );
    a.distortion = Distortion::Pinhole([-0.2, 0.05, 0.002, -0.001, 0.01]);
    let b = Camera::look_at(
        "b",
        [320, 240],
        intrinsics(280.0, 280.0, 161.0, 121.0),
        Point3::new(-3.5, -3.0, 3.0),
        Point3::origin(),
        Vector3::z(),
    );
    let rig = Rig::new(vec![a, b]).unwrap();
    CameraTensors::from_rig(&rig, 32, [0.0; 3], 2.0, Device::Cpu)
        .unwrap()
        .to_kind(Kind::Double)
}

#[test]
fn unprojection_and_aggregation_gradient() {
    let cams = cams();
    let grid = VoxelGrid::new(&cams, 4);
    let weights = random(&[1, 2, 4, 4, 4], 1);
    check("unproject", &random(&[1, 2, 2, 8, 8], 2), |h| {
        (aggregate_views(&unproject(h, &grid), None) * &weights).sum(Kind::Double)
    });
}

#[test]
fn aggregation_over_the_views_present_gradient() {
    let cams = cams();
    let grid = VoxelGrid::new(&cams, 4);
    let weights = random(&[2, 2, 4, 4, 4], 11);
    // The first frame set without its second view, the second with both.
    let present = Tensor::from_slice(&[1.0f64, 0.0, 1.0, 1.0]).view([2, 2]);
    let heatmaps = random(&[2, 2, 2, 8, 8], 12);
    check("aggregate present", &heatmaps, |h| {
        (aggregate_views(&unproject(h, &grid), Some(&present)) * &weights).sum(Kind::Double)
    });
    // The left-out view adds nothing: the first frame set's volume is its first view's.
    let volumes = unproject(&heatmaps, &grid);
    let aggregated = aggregate_views(&volumes, Some(&present));
    assert!(aggregated
        .get(0)
        .allclose(&volumes.get(0).get(0), 1e-12, 1e-12, false));
    let both = aggregate_views(&volumes, None);
    assert!(aggregated.get(1).equal(&both.get(1)));
    assert!(!aggregated.get(0).allclose(&both.get(0), 1e-6, 1e-6, false));
}

#[test]
fn soft_argmax_gradient() {
    let cams = cams();
    let weights = random(&[1, 2, 3], 3);
    check("soft-argmax", &(random(&[1, 2, 3, 3, 3], 4) * 3.0), |v| {
        (soft_argmax(v, &cams.voxel_centres(3), 1.7).points * &weights).sum(Kind::Double)
    });
}

#[test]
fn projection_gradient_with_distortion() {
    let cams = cams();
    let weights = random(&[1, 2, 3, 2], 5);
    check("projection", &(random(&[1, 3, 3], 6) - 0.5), |p| {
        (project_points(p, &cams).normalized * &weights).sum(Kind::Double)
    });
}

#[test]
fn edge_map_gradient_wrt_keypoints_and_weights() {
    let pairs = [(0, 1), (0, 2), (1, 2)];
    let pixel_weights = random(&[1, 2, 1, 6, 7], 7);
    let keypoints = random(&[1, 2, 3, 2], 8) * 1.6 - 0.8;
    let edge_weights = random(&[3], 9) + 0.5;
    let seen = Tensor::ones([1, 2, 3], (Kind::Bool, Device::Cpu));
    check("edges/keypoints", &keypoints, |k| {
        (edge_maps(k, &seen, &pairs, &edge_weights, (6, 7), 0.1) * &pixel_weights).sum(Kind::Double)
    });
    check("edges/weights", &edge_weights, |w| {
        (edge_maps(&keypoints, &seen, &pairs, w, (6, 7), 0.1) * &pixel_weights).sum(Kind::Double)
    });
    let blob_weights = random(&[1, 2, 3, 6, 7], 10);
    check("points", &keypoints, |k| {
        (point_maps(k, &seen, (6, 7), 0.05) * &blob_weights).sum(Kind::Double)
    });
}

#[test]
fn ssim_structure_target_gradient() {
    let b = random(&[1, 3, 9, 9], 11);
    let weights = random(&[1, 1, 9, 9], 12);
    check("ssim", &random(&[1, 3, 9, 9], 13), |a| {
        (structure_target(a, &b, 5, 1.5, 1.0) * &weights).sum(Kind::Double)
    });
}
