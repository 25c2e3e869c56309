//! Refining cameras' rotations and positions from 2D correspondences alone (one world point
//! per frame seen by several views, such as a localiser's centre of the subject), the
//! cameras not named movable fixing the gauge. Resection-intersection: each round, every
//! movable camera is re-posed against the points triangulated from the *other* cameras (so a
//! camera that is off cannot pull them towards itself), by Levenberg-Marquardt (the
//! `levenberg-marquardt` crate) on its 6 pose parameters, with a soft-L1 robust loss (by
//! reweighting) and priors that keep it near its input pose. Each camera's problem is small
//! and dense, so no sparse bundle adjustment is needed; the price is more rounds than a
//! joint solve would take. With one point per frame, re-posing every camera lets the rig
//! drift (a whole rig can turn and stretch to fit the scatter of the points): move only the
//! cameras that are off, and keep at least two fixed.

use crate::rotation::{matrix_to_rodrigues, rodrigues_to_matrix};
use crate::triangulate::{reprojection_errors, triangulate};
use crate::{Camera, Rig};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DVector, Dyn, Owned, Point2, Point3, Vector3, Vector6, U6};

/// One frame's observations: per camera of the rig, the distorted pixel of the frame's point
/// (`None`: not seen).
pub type FrameObservations = Vec<Option<[f64; 2]>>;

/// How [`refine_poses`] weighs the data and the priors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// The soft-L1 loss's scale, pixels: residuals beyond it count about linearly.
    pub robust_px: f64,
    /// The rotation prior's standard deviation, degrees.
    pub rotation_prior_deg: f64,
    /// The position prior's standard deviation, world units.
    pub position_prior: f64,
    /// Resection-intersection rounds at most.
    pub rounds: usize,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            robust_px: 2.0,
            rotation_prior_deg: 5.0,
            position_prior: 100.0,
            rounds: 20,
        }
    }
}

/// How far refinement moved one camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseChange {
    /// The angle of the rotation between the input and the refined orientation, degrees.
    pub rotation_deg: f64,
    /// The distance between the input and the refined camera centre, world units.
    pub position: f64,
}

/// The rig with the cameras `movable` (rig indices) re-posed to agree with the others on
/// `frames` (see the module notes), and each camera's change (zero for the others).
pub fn refine_poses(
    rig: &Rig,
    frames: &[FrameObservations],
    movable: &[usize],
    options: &RefineOptions,
) -> (Rig, Vec<PoseChange>) {
    let mut cameras = rig.cameras().to_vec();
    for _ in 0..options.rounds {
        let mut settled = true;
        for index in worst_first(&cameras, movable, frames, options) {
            if let Some(posed) = repose(&cameras, index, frames, options, &rig.cameras()[index]) {
                let change = pose_change(&cameras[index], &posed);
                // Under 1e-5 degrees and 1e-5 of the position prior's width: no longer moving.
                settled &=
                    change.rotation_deg < 1e-5 && change.position < 1e-5 * options.position_prior;
                cameras[index] = posed;
            }
        }
        if settled {
            break;
        }
    }
    let changes = rig
        .cameras()
        .iter()
        .zip(&cameras)
        .map(|(a, b)| pose_change(a, b))
        .collect();
    let refined = Rig::new(cameras).expect("re-posed cameras keep their names");
    (refined, changes)
}

/// The `movable` cameras, the one whose points disagree most with the other cameras' first
/// (median pixel error), so that a camera that is off is put right before it can bias the
/// others' poses.
fn worst_first(
    cameras: &[Camera],
    movable: &[usize],
    frames: &[FrameObservations],
    options: &RefineOptions,
) -> Vec<usize> {
    // One camera has no order to find (and its points would be triangulated twice).
    if movable.len() < 2 {
        return movable
            .iter()
            .copied()
            .filter(|&i| i < cameras.len())
            .collect();
    }
    let mut order: Vec<(usize, f64)> = movable
        .iter()
        .copied()
        .filter(|&index| index < cameras.len())
        .map(|index| {
            let (points, pixels) = correspondences(cameras, index, frames, options);
            let errors: Vec<f64> = points
                .iter()
                .zip(&pixels)
                .filter_map(|(point, pixel)| {
                    let p = cameras[index].project(point)?;
                    Some((p.x - pixel.x).hypot(p.y - pixel.y))
                })
                .collect();
            (index, upper_median(&errors))
        })
        .collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1));
    order.into_iter().map(|(index, _)| index).collect()
}

/// For camera `index`: the points the other cameras triangulate in `frames` where it saw
/// one too, and its pixels of them. An other camera whose pixel disagrees with the point by
/// more than `outlier_factor` times the robust scale is left out and the point made again,
/// while two remain.
fn correspondences(
    cameras: &[Camera],
    index: usize,
    frames: &[FrameObservations],
    options: &RefineOptions,
) -> (Vec<Point3<f64>>, Vec<Point2<f64>>) {
    let mut points = Vec::new();
    let mut pixels = Vec::new();
    for frame in frames {
        let Some(seen) = frame.get(index).copied().flatten() else {
            continue;
        };
        let (mut others, mut others_pixels): (Vec<&Camera>, Vec<Point2<f64>>) = frame
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != index && *i < cameras.len())
            .filter_map(|(i, p)| p.map(|p| (&cameras[i], Point2::new(p[0], p[1]))))
            .unzip();
        while others.len() >= 2 {
            let Some(point) = triangulate(&others, &others_pixels, &vec![1.0; others.len()]) else {
                break;
            };
            let errors = reprojection_errors(&others, &others_pixels, &point);
            let (worst, error) = errors
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            if error <= OUTLIER_FACTOR * options.robust_px {
                points.push(point);
                pixels.push(Point2::new(seen[0], seen[1]));
                break;
            }
            others.remove(worst);
            others_pixels.remove(worst);
        }
    }
    (points, pixels)
}

/// The middle value of `values` (the upper of the two middle ones for an even count; 0 for
/// none).
fn upper_median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}

/// A view whose pixel is further than this many robust scales from the point the others
/// triangulate is left out of that point.
const OUTLIER_FACTOR: f64 = 3.0;

/// How far `b` is posed from `a`.
pub fn pose_change(a: &Camera, b: &Camera) -> PoseChange {
    let relative = b.r * a.r.transpose();
    PoseChange {
        rotation_deg: matrix_to_rodrigues(&relative).norm().to_degrees(),
        position: (b.centre() - a.centre()).norm(),
    }
}

/// Camera `index` of `cameras` re-posed against the points the other cameras triangulate in
/// `frames`; `None` when fewer than 3 frames give it a point.
fn repose(
    cameras: &[Camera],
    index: usize,
    frames: &[FrameObservations],
    options: &RefineOptions,
    input: &Camera,
) -> Option<Camera> {
    let (points, pixels) = correspondences(cameras, index, frames, options);
    if points.len() < 3 {
        return None;
    }
    let mut problem = Resection {
        start: cameras[index].clone(),
        input_r: input.r,
        input_centre: input.centre().coords,
        points,
        pixels,
        weights: Vec::new(),
        params: Vector6::zeros(),
        options: *options,
    };
    // Soft-L1 by reweighting: a few solves, each with the weights of the last residuals.
    for _ in 0..3 {
        problem.weights = problem.robust_weights();
        let (solved, _) = LevenbergMarquardt::new().minimize(problem);
        problem = solved;
    }
    Some(problem.camera())
}

/// The pose of one camera against fixed points: parameters are a rotation vector applied
/// before its start orientation and a shift of its centre, both 0 at the start.
struct Resection {
    start: Camera,
    input_r: nalgebra::Matrix3<f64>,
    input_centre: Vector3<f64>,
    points: Vec<Point3<f64>>,
    pixels: Vec<Point2<f64>>,
    weights: Vec<f64>,
    params: Vector6<f64>,
    options: RefineOptions,
}

impl Resection {
    fn camera_at(&self, p: &Vector6<f64>) -> Camera {
        let mut camera = self.start.clone();
        let r = rodrigues_to_matrix(&Vector3::new(p[0], p[1], p[2])) * self.start.r;
        let centre = self.start.centre().coords + Vector3::new(p[3], p[4], p[5]);
        camera.r = r;
        camera.t = -(r * centre);
        camera
    }

    fn camera(&self) -> Camera {
        self.camera_at(&self.params)
    }

    /// Per point, projection minus observed pixel with `camera`.
    fn pixel_errors(&self, camera: &Camera) -> Option<Vec<[f64; 2]>> {
        self.points
            .iter()
            .zip(&self.pixels)
            .map(|(point, pixel)| {
                let projected = camera.project(point)?;
                Some([projected.x - pixel.x, projected.y - pixel.y])
            })
            .collect()
    }

    /// Data residuals (2 per point, pixels, times the square root of the point's weight),
    /// then the priors (3 for the rotation, 3 for the centre, against the input pose).
    fn residuals_at(&self, p: &Vector6<f64>) -> Option<DVector<f64>> {
        let camera = self.camera_at(p);
        let errors = self.pixel_errors(&camera)?;
        let n = errors.len();
        let mut out = DVector::zeros(2 * n + 6);
        for (i, error) in errors.iter().enumerate() {
            let w = self.weights.get(i).copied().unwrap_or(1.0).sqrt();
            out[2 * i] = w * error[0];
            out[2 * i + 1] = w * error[1];
        }
        let rotation = matrix_to_rodrigues(&(camera.r * self.input_r.transpose()));
        let shift = camera.centre().coords - self.input_centre;
        let sigma_r = self
            .options
            .rotation_prior_deg
            .to_radians()
            .max(f64::MIN_POSITIVE);
        let sigma_c = self.options.position_prior.max(f64::MIN_POSITIVE);
        for a in 0..3 {
            out[2 * n + a] = rotation[a] / sigma_r;
            out[2 * n + 3 + a] = shift[a] / sigma_c;
        }
        Some(out)
    }

    /// Soft-L1 weights of the current residuals, 1 / sqrt(1 + (r / scale)^2), and 0 beyond
    /// [`OUTLIER_FACTOR`] times the larger of the scale and the median residual (a pixel of
    /// something else does not pull at all, while a camera that is off everywhere still
    /// moves).
    fn robust_weights(&self) -> Vec<f64> {
        let Some(errors) = self.pixel_errors(&self.camera()) else {
            return vec![1.0; self.points.len()];
        };
        let lengths: Vec<f64> = errors.iter().map(|e| e[0].hypot(e[1])).collect();
        let typical = upper_median(&lengths);
        let scale = self.options.robust_px.max(f64::MIN_POSITIVE);
        let cut = OUTLIER_FACTOR * scale.max(typical);
        lengths
            .iter()
            .map(|&r| {
                if r > cut {
                    0.0
                } else {
                    1.0 / (1.0 + (r / scale).powi(2)).sqrt()
                }
            })
            .collect()
    }
}

impl LeastSquaresProblem<f64, Dyn, U6> for Resection {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U6>;
    type ParameterStorage = Owned<f64, U6>;

    fn set_params(&mut self, x: &Vector6<f64>) {
        self.params = *x;
    }

    fn params(&self) -> Vector6<f64> {
        self.params
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.params)
    }

    /// Central differences (the projection's own derivatives through distortion are not
    /// worth writing for 6 parameters).
    fn jacobian(&self) -> Option<nalgebra::OMatrix<f64, Dyn, U6>> {
        let mut jacobian = nalgebra::OMatrix::<f64, Dyn, U6>::zeros(2 * self.points.len() + 6);
        let scale = self.start.centre().coords.norm().max(1.0);
        for j in 0..6 {
            let h = if j < 3 { 1e-7 } else { 1e-7 * scale };
            let mut plus = self.params;
            let mut minus = self.params;
            plus[j] += h;
            minus[j] -= h;
            let difference = (self.residuals_at(&plus)? - self.residuals_at(&minus)?) / (2.0 * h);
            jacobian.set_column(j, &difference);
        }
        Some(jacobian)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intrinsics;

    fn ring() -> Rig {
        let k = intrinsics(500.0, 500.0, 319.5, 239.5);
        let cameras = (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
                let eye = Point3::new(1500.0 * a.cos(), 1500.0 * a.sin(), 900.0);
                Camera::look_at(
                    &format!("cam_{i}"),
                    [640, 480],
                    k,
                    eye,
                    Point3::new(0.0, 0.0, 100.0),
                    Vector3::z(),
                )
            })
            .collect();
        Rig::new(cameras).unwrap()
    }

    /// Points on a spiral through the volume, seen by every camera of `rig` (exact pixels).
    fn observations(rig: &Rig, count: usize) -> Vec<FrameObservations> {
        (0..count)
            .map(|i| {
                let t = i as f64 / count as f64;
                let a = 12.0 * t;
                let point = Point3::new(300.0 * a.cos() * t, 250.0 * a.sin(), 50.0 + 200.0 * t);
                rig.cameras()
                    .iter()
                    .map(|c| c.project(&point).map(|p| [p.x, p.y]))
                    .collect()
            })
            .collect()
    }

    /// `camera` turned by `angle_deg` about the world's vertical at its centre and moved by
    /// `shift`.
    fn disturbed(camera: &Camera, angle_deg: f64, shift: Vector3<f64>) -> Camera {
        let mut moved = camera.clone();
        let turn = rodrigues_to_matrix(
            &(Vector3::new(0.2, 1.0, 0.1).normalize() * angle_deg.to_radians()),
        );
        let centre = camera.centre().coords + shift;
        moved.r = turn * camera.r;
        moved.t = -(moved.r * centre);
        moved
    }

    #[test]
    fn a_disturbed_camera_returns_to_where_the_others_see_it() {
        let truth = ring();
        let frames = observations(&truth, 200);
        let mut cameras = truth.cameras().to_vec();
        cameras[2] = disturbed(&cameras[2], 1.5, Vector3::new(20.0, -10.0, 5.0));
        let start = Rig::new(cameras).unwrap();
        let before = pose_change(&truth.cameras()[2], &start.cameras()[2]);
        assert!(before.rotation_deg > 1.4);
        let (refined, changes) =
            refine_poses(&start, &frames, &[1, 2, 3], &RefineOptions::default());
        let after = pose_change(&truth.cameras()[2], &refined.cameras()[2]);
        // Points on both sides of a camera fix its pose up to what one point per frame
        // cannot tell (a little slide along the direction it looks in).
        assert!(after.rotation_deg < 0.02, "{after:?}");
        for (camera, frame) in refined.cameras().iter().zip(0..) {
            let error = frames
                .iter()
                .filter_map(|f| {
                    let seen = f[frame]?;
                    let point = triangulate(
                        &truth.cameras().iter().collect::<Vec<_>>(),
                        &f.iter()
                            .map(|p| Point2::new(p.unwrap()[0], p.unwrap()[1]))
                            .collect::<Vec<_>>(),
                        &[1.0; 4],
                    )?;
                    let p = camera.project(&point)?;
                    Some((p.x - seen[0]).hypot(p.y - seen[1]))
                })
                .fold(0.0f64, f64::max);
            assert!(error < 0.05, "{}: {error} px", camera.name);
        }
        // The gauge camera does not move; the disturbed one moved back by about what it was
        // moved.
        assert_eq!(
            changes[0],
            PoseChange {
                rotation_deg: 0.0,
                position: 0.0
            }
        );
        assert!(
            (changes[2].rotation_deg - 1.5).abs() < 0.05,
            "{:?}",
            changes[2]
        );
    }

    #[test]
    fn only_the_movable_camera_moves_and_it_returns_exactly() {
        let truth = ring();
        let frames = observations(&truth, 100);
        let mut cameras = truth.cameras().to_vec();
        cameras[3] = disturbed(&cameras[3], 2.0, Vector3::new(-15.0, 5.0, 10.0));
        let start = Rig::new(cameras).unwrap();
        let (refined, changes) = refine_poses(&start, &frames, &[3], &RefineOptions::default());
        for (i, change) in changes.iter().enumerate().take(3) {
            assert_eq!(refined.cameras()[i], start.cameras()[i]);
            assert_eq!(change.rotation_deg, 0.0);
        }
        let after = pose_change(&truth.cameras()[3], &refined.cameras()[3]);
        assert!(
            after.rotation_deg < 1e-3 && after.position < 0.1,
            "{after:?}"
        );
    }

    #[test]
    fn an_exact_rig_stays_where_it_is_and_outliers_do_not_move_it() {
        let truth = ring();
        let mut frames = observations(&truth, 120);
        // Every tenth frame, camera 3 sees something else 40 px away.
        for frame in frames.iter_mut().step_by(10) {
            if let Some(p) = frame[3].as_mut() {
                p[0] += 40.0;
            }
        }
        let (refined, changes) =
            refine_poses(&truth, &frames, &[1, 2, 3], &RefineOptions::default());
        for (change, camera) in changes.iter().zip(refined.cameras()) {
            assert!(
                change.rotation_deg < 0.01 && change.position < 1.0,
                "{}: {change:?}",
                camera.name
            );
        }
    }

    #[test]
    fn too_few_points_leave_a_camera_as_it_was() {
        let truth = ring();
        let mut cameras = truth.cameras().to_vec();
        cameras[1] = disturbed(&cameras[1], 1.0, Vector3::zeros());
        let start = Rig::new(cameras).unwrap();
        let frames = observations(&truth, 2);
        let (refined, changes) = refine_poses(&start, &frames, &[1], &RefineOptions::default());
        assert_eq!(refined.cameras()[1], start.cameras()[1]);
        assert_eq!(
            changes[1],
            PoseChange {
                rotation_deg: 0.0,
                position: 0.0
            }
        );
    }
}
