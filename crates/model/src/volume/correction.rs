//! Learned corrections of the calibration (`train.cameras.refine`, the paper's future work):
//! each camera but the first, which fixes the gauge, gets a rotation about its own centre and
//! a shift of that centre, `x_cam' = exp([w]x) (R x + t) + s`, applied to the camera tensors so
//! that every lifting, projection and reconstruction sees the corrected rig and trains it by
//! the same losses; a Gaussian prior pulls the corrections towards zero. The parameters are in
//! units of the prior's standard deviations, so one learning rate suits both kinds.

use super::cameras::CameraTensors;
use geometry::nalgebra::Vector3;
use geometry::rotation::rodrigues_to_matrix;
use geometry::{Camera, Rig};
use preset::train::CameraRefinement;
use serde::{Deserialize, Serialize};
use tch::{nn, Kind, Tensor};

/// Var-store sub-path of the corrections (they have their own optimizer).
pub const CAMERAS_PATH: &str = "cameras";

/// How far training moved one camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraChange {
    /// The camera's name.
    pub name: String,
    /// The rotation about the camera's centre, as a rotation vector in camera coordinates,
    /// radians.
    pub rotation: [f64; 3],
    /// The shift added to camera coordinates, world units.
    pub shift: [f64; 3],
    /// The angle of the rotation, degrees.
    pub rotation_deg: f64,
    /// How far the camera's centre moved, world units (the shift's length: the rotation turns
    /// the camera about its centre).
    pub centre_moved: f64,
}

impl CameraChange {
    /// `camera` with this change applied (same intrinsics and distortion).
    pub fn apply(&self, camera: &Camera) -> Camera {
        let turn = rodrigues_to_matrix(&Vector3::from(self.rotation));
        Camera {
            r: turn * camera.r,
            t: turn * camera.t + Vector3::from(self.shift),
            ..camera.clone()
        }
    }
}

/// The learned corrections of a rig's cameras.
pub struct CameraCorrections {
    /// `[V, 3]` rotation vectors in units of the rotation prior (row 0 held at zero).
    pub rotation: Tensor,
    /// `[V, 3]` shifts in camera coordinates in units of the shift prior (row 0 held at
    /// zero).
    pub shift: Tensor,
    /// The cameras, in the order of the rows.
    names: Vec<String>,
    /// Radians per unit of `rotation`.
    rotation_scale: f64,
    /// World units per unit of `shift`.
    shift_scale: f64,
    prior_weight: f64,
}

impl CameraCorrections {
    /// Zero corrections of the cameras `names` (rig order; the first fixes the gauge) as
    /// trainable variables of `path`, in the units of `options`' priors, the shift's a share
    /// of `cube_side`.
    pub fn new(
        path: &nn::Path,
        names: Vec<String>,
        options: &CameraRefinement,
        cube_side: f64,
    ) -> CameraCorrections {
        let views = names.len() as i64;
        CameraCorrections {
            rotation: path.zeros("rotation", &[views, 3]),
            shift: path.zeros("shift", &[views, 3]),
            names,
            rotation_scale: options.rotation_prior_deg.to_radians(),
            shift_scale: options.shift_prior * cube_side,
            prior_weight: options.prior_weight,
        }
    }

    /// The cameras corrected, in rig order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The trainable tensors by var-store name: the camera optimizer's group.
    pub fn parameters(&self) -> Vec<(String, Tensor)> {
        vec![
            (
                format!("{CAMERAS_PATH}.rotation"),
                self.rotation.shallow_clone(),
            ),
            (format!("{CAMERAS_PATH}.shift"), self.shift.shallow_clone()),
        ]
    }

    /// `[V, 3]` rotation vectors (radians) and shifts (world units) of the views `names`, in
    /// their order, on `device`: zero for the first camera and for a camera not corrected.
    fn rows(&self, names: &[String], device: tch::Device) -> (Tensor, Tensor) {
        let views = self.names.len();
        let unknown = views as i64;
        let index: Vec<i64> = names
            .iter()
            .map(|n| {
                self.names
                    .iter()
                    .position(|m| m == n)
                    .map_or(unknown, |i| i as i64)
            })
            .collect();
        let on = (self.rotation.kind(), self.rotation.device());
        let index = Tensor::from_slice(&index).to_device(on.1);
        // Row `views` is the zero of a camera not corrected; row 0 is held at zero.
        let mut held = vec![1f32; views + 1];
        held[0] = 0.0;
        held[views] = 0.0;
        let held = Tensor::from_slice(&held)
            .view([-1, 1])
            .to_kind(on.0)
            .to_device(on.1);
        let pick = |t: &Tensor, scale: f64| {
            let padded = Tensor::cat(&[t, &Tensor::zeros([1, 3], on)], 0) * &held;
            (padded.index_select(0, &index) * scale).to_device(device)
        };
        (
            pick(&self.rotation, self.rotation_scale),
            pick(&self.shift, self.shift_scale),
        )
    }

    /// `cameras` with the corrections applied to their rotations and translations
    /// (differentiable in the corrections); everything else shared.
    pub fn apply(&self, cameras: &CameraTensors) -> CameraTensors {
        let (rotation, shift) = self.rows(&cameras.names, cameras.device());
        let kind = cameras.r.kind();
        let turn = rotation_matrices(&rotation).to_kind(kind).unsqueeze(0);
        CameraTensors {
            names: cameras.names.clone(),
            k: cameras.k.shallow_clone(),
            k_normalized: cameras.k_normalized.shallow_clone(),
            r: turn.matmul(&cameras.r),
            t: turn.matmul(&cameras.t.unsqueeze(-1)).squeeze_dim(-1)
                + shift.to_kind(kind).unsqueeze(0),
            distortion: cameras.distortion.shallow_clone(),
            cube_centres: cameras.cube_centres.shallow_clone(),
            image_size: cameras.image_size,
            cube_side: cameras.cube_side,
            samples: cameras.samples.clone(),
        }
    }

    /// The prior's term of the loss: `prior_weight / 2` times the sum of the squared
    /// corrections of every camera but the first, in units of the prior's deviations.
    pub fn prior(&self) -> Tensor {
        let free = |t: &Tensor| t.narrow(0, 1, t.size()[0] - 1).square().sum(Kind::Float);
        (free(&self.rotation) + free(&self.shift)) * (0.5 * self.prior_weight)
    }

    /// Each camera's change so far, in rig order.
    pub fn changes(&self) -> Vec<CameraChange> {
        let (rotation, shift) = tch::no_grad(|| self.rows(&self.names, tch::Device::Cpu));
        let values = |t: &Tensor| -> Vec<f64> {
            Vec::<f64>::try_from(t.to_kind(Kind::Double).flatten(0, -1)).unwrap_or_default()
        };
        let (rotation, shift) = (values(&rotation), values(&shift));
        self.names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let w = [rotation[3 * i], rotation[3 * i + 1], rotation[3 * i + 2]];
                let s = [shift[3 * i], shift[3 * i + 1], shift[3 * i + 2]];
                CameraChange {
                    name: name.clone(),
                    rotation: w,
                    shift: s,
                    rotation_deg: Vector3::from(w).norm().to_degrees(),
                    centre_moved: Vector3::from(s).norm(),
                }
            })
            .collect()
    }
}

/// `rig` with `changes` applied to the cameras they name.
pub fn corrected_rig(rig: &Rig, changes: &[CameraChange]) -> Rig {
    let cameras = rig
        .cameras()
        .iter()
        .map(
            |camera| match changes.iter().find(|c| c.name == camera.name) {
                Some(change) => change.apply(camera),
                None => camera.clone(),
            },
        )
        .collect();
    Rig::new(cameras).expect("the names of a rig's cameras are distinct")
}

/// `[V, 3, 3]` rotation matrices `exp([w]x)` of `[V, 3]` rotation vectors (differentiable at
/// zero, where the Rodrigues formula's angle is not).
pub fn rotation_matrices(vectors: &Tensor) -> Tensor {
    let parts = vectors.unbind(1);
    let (x, y, z) = (&parts[0], &parts[1], &parts[2]);
    let zero = x.zeros_like();
    Tensor::stack(&[&zero, &(-z), y, z, &zero, &(-x), &(-y), x, &zero], 1)
        .view([-1, 3, 3])
        .linalg_matrix_exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::project::project_points;
    use geometry::nalgebra::Point3;
    use tch::nn::OptimizerConfig;
    use tch::Device;

    const CUBE: f64 = 600.0;

    /// The first `views` of four 128 px cameras 1000 from the origin's vertical, 667 up,
    /// looking at the origin from the four sides.
    fn rig(views: usize) -> Rig {
        let sides = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
        let camera = |(i, [x, y]): (usize, &[f64; 2])| {
            let centre = Point3::new(1000.0 * x, 1000.0 * y, 667.0);
            let k = geometry::intrinsics(110.0, 110.0, 63.5, 63.5);
            Camera::look_at(
                &format!("cam_{i}"),
                [128, 128],
                k,
                centre,
                Point3::origin(),
                Vector3::z(),
            )
        };
        Rig::new(sides.iter().enumerate().take(views).map(camera).collect()).unwrap()
    }

    fn options() -> CameraRefinement {
        CameraRefinement {
            refine: true,
            ..CameraRefinement::default()
        }
    }

    fn names(rig: &Rig) -> Vec<String> {
        rig.names().iter().map(|n| n.to_string()).collect()
    }

    fn tensors(rig: &Rig) -> CameraTensors {
        CameraTensors::from_rig(rig, 64, [0.0; 3], CUBE, Device::Cpu).unwrap()
    }

    /// `cam_1` turned by 1 degree about an oblique axis and its centre moved by 20.
    fn perturbation() -> CameraChange {
        let axis = Vector3::new(1.0, -2.0, 2.0).normalize() * 1f64.to_radians();
        CameraChange {
            name: "cam_1".into(),
            rotation: axis.into(),
            shift: [12.0, -16.0, 0.0],
            rotation_deg: 1.0,
            centre_moved: 20.0,
        }
    }

    fn set_row(variable: &Tensor, row: i64, values: [f64; 3]) {
        tch::no_grad(|| {
            variable
                .get(row)
                .copy_(&Tensor::from_slice(&values).to_kind(variable.kind()))
        });
    }

    fn max_difference(a: &Tensor, b: &Tensor) -> f64 {
        (a - b).abs().max().double_value(&[])
    }

    #[test]
    fn rotation_matrices_are_the_rodrigues_rotations_and_differentiable_at_zero() {
        let vectors = [
            [0.0, 0.0, 0.0],
            [0.3, -0.2, 0.5],
            [1e-9, 0.0, -2e-9],
            [2.0, 1.0, -1.5],
        ];
        let flat: Vec<f64> = vectors.iter().flatten().copied().collect();
        let input = Tensor::from_slice(&flat)
            .view([4, 3])
            .set_requires_grad(true);
        let matrices = rotation_matrices(&input);
        for (i, v) in vectors.iter().enumerate() {
            let expected = rodrigues_to_matrix(&Vector3::from(*v));
            for (r, c) in (0..3usize).flat_map(|r| (0..3usize).map(move |c| (r, c))) {
                let got = matrices.double_value(&[i as i64, r as i64, c as i64]);
                assert!((got - expected[(r, c)]).abs() < 1e-12, "{v:?} ({r}, {c})");
            }
        }
        matrices.select(0, 0).get(0).get(1).backward();
        let gradient = input.grad();
        assert!(gradient.isfinite().all().int64_value(&[]) == 1);
        // d R[0][1] / d w_z at zero is -1 (R = I + [w]x + ...).
        assert!((gradient.double_value(&[0, 2]) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn corrections_set_to_undo_a_known_perturbation_give_back_the_true_cameras() {
        let truth = rig(4);
        let change = perturbation();
        let off = corrected_rig(&truth, std::slice::from_ref(&change));
        assert!(off.cameras()[1].r != truth.cameras()[1].r);
        let vs = nn::VarStore::new(Device::Cpu);
        let corrections = CameraCorrections::new(&vs.root(), names(&truth), &options(), CUBE);
        let undo = rodrigues_to_matrix(&-Vector3::from(change.rotation));
        let undo_shift = -(undo * Vector3::from(change.shift));
        let options = options();
        let w = -Vector3::from(change.rotation) / options.rotation_prior_deg.to_radians();
        set_row(&corrections.rotation, 1, w.into());
        set_row(
            &corrections.shift,
            1,
            (undo_shift / (options.shift_prior * CUBE)).into(),
        );
        let (applied, exact) = (corrections.apply(&tensors(&off)), tensors(&truth));
        assert!(max_difference(&applied.r, &exact.r) < 1e-6);
        assert!(max_difference(&applied.t, &exact.t) < 1e-3);
        let changes = corrections.changes();
        assert!((changes[1].rotation_deg - 1.0).abs() < 1e-5);
        assert!((changes[1].centre_moved - 20.0).abs() < 1e-4);
        let restored = corrected_rig(&off, &changes);
        let camera = &restored.cameras()[1];
        assert!((camera.r - truth.cameras()[1].r).abs().max() < 1e-6);
        assert!((camera.centre() - truth.cameras()[1].centre()).norm() < 1e-3);
    }

    #[test]
    fn the_first_camera_and_cameras_not_corrected_stay_as_given() {
        let truth = rig(4);
        let vs = nn::VarStore::new(Device::Cpu);
        let first_three = names(&truth)[..3].to_vec();
        let corrections = CameraCorrections::new(&vs.root(), first_three, &options(), CUBE);
        for row in 0..3 {
            set_row(&corrections.rotation, row, [0.1, 0.2, -0.3]);
            set_row(&corrections.shift, row, [1.0, -1.0, 0.5]);
        }
        let (given, applied) = (tensors(&truth), corrections.apply(&tensors(&truth)));
        for view in [0, 3] {
            assert!(max_difference(&applied.r.select(1, view), &given.r.select(1, view)) == 0.0);
            assert!(max_difference(&applied.t.select(1, view), &given.t.select(1, view)) == 0.0);
        }
        assert!(max_difference(&applied.r.select(1, 1), &given.r.select(1, 1)) > 1e-3);
        let changes = corrections.changes();
        assert_eq!(
            (changes[0].rotation_deg, changes[0].centre_moved),
            (0.0, 0.0)
        );
        // The prior counts the two free cameras only: 0.5 w (2 (0.01 + 0.04 + 0.09) + 2 2.25).
        let expected = 0.5 * 0.01 * (2.0 * 0.14 + 2.0 * 2.25);
        assert!((corrections.prior().double_value(&[]) - expected).abs() < 1e-7);
        let world = Tensor::from_slice(&[10.0f32, 20.0, 30.0]).view([1, 1, 3]);
        let projected = project_points(&world, &applied).normalized;
        projected.sum(Kind::Float).backward();
        let gradient = corrections.rotation.grad();
        assert_eq!(
            gradient.get(0).abs().sum(Kind::Float).double_value(&[]),
            0.0
        );
        assert!(gradient.get(1).abs().sum(Kind::Float).double_value(&[]) > 0.0);
    }

    #[test]
    fn the_gradient_of_a_projection_matches_finite_differences() {
        let truth = rig(3);
        let mut vs = nn::VarStore::new(Device::Cpu);
        let corrections = CameraCorrections::new(&vs.root(), names(&truth), &options(), CUBE);
        vs.double();
        set_row(&corrections.rotation, 1, [0.4, -0.3, 0.2]);
        set_row(&corrections.shift, 2, [0.5, 0.1, -0.7]);
        let cameras = tensors(&truth).to_kind(Kind::Double);
        let world = Tensor::from_slice(&[40.0, -30.0, 25.0, -60.0, 10.0, 80.0]).view([1, 2, 3]);
        let weights = Tensor::from_slice(&[0.3, -1.1, 0.7, 0.2]).view([1, 1, 1, 4]);
        let objective = |c: &CameraCorrections| {
            let n = project_points(&world, &c.apply(&cameras)).normalized;
            (n.view([1, 3, 1, 4]) * &weights).sum(Kind::Double)
        };
        objective(&corrections).backward();
        for variable in [&corrections.rotation, &corrections.shift] {
            let analytic = variable.grad().copy();
            for (row, col) in [(1, 0), (1, 2), (2, 1), (2, 2)] {
                let at = |delta: f64| {
                    let before = variable.double_value(&[row, col]);
                    tch::no_grad(|| {
                        let _ = variable.get(row).get(col).fill_(before + delta);
                    });
                    let value = tch::no_grad(|| objective(&corrections).double_value(&[]));
                    tch::no_grad(|| {
                        let _ = variable.get(row).get(col).fill_(before);
                    });
                    value
                };
                let numeric = (at(1e-6) - at(-1e-6)) / 2e-6;
                let exact = analytic.double_value(&[row, col]);
                assert!(
                    (numeric - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                    "({row}, {col}): {numeric} against {exact}"
                );
            }
        }
    }

    /// Trains the corrections alone, Adam at 0.03 then 0.003, on the true images of 60
    /// points for a rig whose `cam_1` is off by [`perturbation`], with the prior at
    /// `prior_weight`: the residual in pixels of the 64-pixel input (RMS) before and after, and
    /// the largest angle (degrees) and centre distance between a refined camera and the truth.
    fn refine_against_true_images(prior_weight: f64) -> (f64, f64, f64, f64) {
        let truth = rig(4);
        let off = corrected_rig(&truth, &[perturbation()]);
        let points: Vec<f64> = (0..60)
            .flat_map(|i| {
                let f = i as f64;
                [
                    200.0 * (f * 0.7).sin(),
                    200.0 * (f * 1.3).cos(),
                    150.0 * (f * 0.37).sin(),
                ]
            })
            .collect();
        let world = Tensor::from_slice(&points)
            .view([1, 60, 3])
            .to_kind(Kind::Float);
        let seen = project_points(&world, &tensors(&truth)).normalized;
        let residual = |c: &CameraTensors| {
            let p = project_points(&world, c).normalized;
            ((p - &seen) * 32.0).square().mean(Kind::Float)
        };
        let vs = nn::VarStore::new(Device::Cpu);
        let options = CameraRefinement {
            prior_weight,
            ..options()
        };
        let corrections = CameraCorrections::new(&vs.root(), names(&truth), &options, CUBE);
        let mut optimizer = tch::nn::Adam::default().build(&vs, 0.03).unwrap();
        let cameras = tensors(&off);
        for step in 0..3000 {
            if step == 2000 {
                optimizer.set_lr(0.003);
            }
            optimizer.zero_grad();
            (residual(&corrections.apply(&cameras)) + corrections.prior()).backward();
            optimizer.step();
        }
        let rms = |c: &CameraTensors| tch::no_grad(|| residual(c).sqrt().double_value(&[]));
        let restored = corrected_rig(&off, &corrections.changes());
        let (mut degrees, mut distance) = (0f64, 0f64);
        for (camera, true_camera) in restored.cameras().iter().zip(truth.cameras()) {
            let turn =
                geometry::rotation::matrix_to_rodrigues(&(camera.r * true_camera.r.transpose()));
            degrees = degrees.max(turn.norm().to_degrees());
            distance = distance.max((camera.centre() - true_camera.centre()).norm());
        }
        (
            rms(&cameras),
            rms(&corrections.apply(&cameras)),
            degrees,
            distance,
        )
    }

    #[test]
    fn training_the_corrections_on_the_true_images_of_points_recovers_a_perturbed_camera() {
        let (before, after, degrees, distance) = refine_against_true_images(1e-5);
        assert!(before > 0.3 && after < 0.01, "{before} px -> {after} px");
        assert!(
            degrees < 0.05 && distance < 1.0,
            "{degrees} degrees, {distance} from the truth"
        );
        // The default prior settles where a smaller correction explains the images almost as
        // well (about half the perturbation here): rotating a camera about its centre and
        // shifting it look alike in the images of a compact set of points.
        let (_, after, _, _) = refine_against_true_images(0.01);
        assert!(after < 0.05, "{after} px with the default prior");
    }
}
