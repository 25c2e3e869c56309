//! The one place where a `geometry::Rig` becomes camera tensors for the network: the rig is
//! resized to the square model input with `Rig::resized`, checked (finite numbers, pinhole
//! distortion, a cube some camera sees), and the cube of the volumetric bottleneck is set.

use crate::ModelError;
use geometry::nalgebra::{Matrix3, Point3};
use geometry::pixel::pixel_to_normalized;
use geometry::{Camera, Distortion, Rig};
use tch::{Device, Kind, Tensor};

/// Camera matrices of V views at the model input size, and the cube of the volume.
#[derive(Debug)]
pub struct CameraTensors {
    /// Camera names, in rig order (view order of every `[.., V, ..]` tensor).
    pub names: Vec<String>,
    /// `[V, 3, 3]` intrinsics in pixels of the resized image.
    pub k: Tensor,
    /// `[V, 3, 3]` intrinsics mapping distorted camera coordinates straight to normalized
    /// image coordinates (`geometry::pixel`, align_corners = false) of the resized image.
    pub k_normalized: Tensor,
    /// `[V, 3, 3]` rotations world -> camera.
    pub r: Tensor,
    /// `[V, 3]` translations world -> camera.
    pub t: Tensor,
    /// `[V, 5]` OpenCV pinhole distortion `[k1, k2, p1, p2, k3]`.
    pub distortion: Tensor,
    /// Resized image size `[width, height]` (the square model input).
    pub image_size: [u32; 2],
    /// Cube centre in world units.
    pub cube_centre: [f64; 3],
    /// Cube side in world units.
    pub cube_side: f64,
    /// The resized rig the tensors were built from.
    pub rig: Rig,
}

/// Largest deviation of R R^T from the identity accepted as a rotation.
const ROTATION_TOLERANCE: f64 = 1e-4;
/// Cube samples per side used by [`CameraTensors::check_cube_visibility`].
const VISIBILITY_SAMPLES: usize = 8;

impl CameraTensors {
    /// Resizes `rig` to `input_size` x `input_size`, checks every camera and the cube, and
    /// builds the float tensors on `device`.
    pub fn from_rig(
        rig: &Rig,
        input_size: u32,
        cube_centre: [f64; 3],
        cube_side: f64,
        device: Device,
    ) -> Result<Self, ModelError> {
        if rig.is_empty() {
            return Err(ModelError::Camera {
                camera: "(none)".into(),
                problem: "the rig has no camera".into(),
            });
        }
        if input_size == 0 {
            return Err(ModelError::Config("input_size must be > 0".into()));
        }
        if !(cube_side.is_finite() && cube_side > 0.0) || cube_centre.iter().any(|c| !c.is_finite())
        {
            return Err(ModelError::Config(format!(
                "cube centre {cube_centre:?} and side {cube_side} must be finite, side > 0"
            )));
        }
        rig.cameras().iter().try_for_each(check_camera)?;
        let resized = rig.resized(input_size, input_size);
        let tensors = Self::build(resized, cube_centre, cube_side, Kind::Float, device);
        tensors.check_cube_visibility()?;
        Ok(tensors)
    }

    /// Tensors of `rig` (already at the model input size) in `kind` on `device`, computed in
    /// float64 from the `geometry` cameras.
    fn build(rig: Rig, cube_centre: [f64; 3], cube_side: f64, kind: Kind, device: Device) -> Self {
        let cams = rig.cameras();
        let v = cams.len() as i64;
        let stack = |values: Vec<f64>, shape: &[i64]| {
            Tensor::from_slice(&values)
                .view(shape)
                .to_kind(kind)
                .to_device(device)
        };
        let matrices = |f: &dyn Fn(&Camera) -> Matrix3<f64>| {
            stack(
                cams.iter().flat_map(|c| row_major(&f(c))).collect(),
                &[v, 3, 3],
            )
        };
        CameraTensors {
            names: cams.iter().map(|c| c.name.clone()).collect(),
            k: matrices(&|c| c.k),
            k_normalized: matrices(&normalizing_intrinsics),
            r: matrices(&|c| c.r),
            t: stack(
                cams.iter().flat_map(|c| c.t.iter().copied()).collect(),
                &[v, 3],
            ),
            distortion: stack(
                cams.iter()
                    .flat_map(|c| c.distortion.coefficients())
                    .collect(),
                &[v, 5],
            ),
            image_size: [cams[0].width(), cams[0].height()],
            cube_centre,
            cube_side,
            rig: rig.clone(),
        }
    }

    /// Number of views V.
    pub fn views(&self) -> usize {
        self.names.len()
    }

    /// The same cameras with every tensor converted to `kind` (e.g. `Kind::Double` for
    /// gradient checks).
    pub fn to_kind(&self, kind: Kind) -> Self {
        Self::build(
            self.rig.clone(),
            self.cube_centre,
            self.cube_side,
            kind,
            self.device(),
        )
    }

    /// Device of the tensors.
    pub fn device(&self) -> Device {
        self.k.device()
    }

    /// `[B^3, 3]` world coordinates of the voxel centres of a `side`^3 cube. Voxel (ix, iy, iz)
    /// is flat index `(ix * B + iy) * B + iz` and sits at dims (2, 3, 4) of a `[N, C, B, B, B]`
    /// volume; its centre is `centre + cube_side * ((i + 0.5) / B - 0.5)` per axis.
    pub fn voxel_centres(&self, side: usize) -> Tensor {
        let kind = self.k.kind();
        let b = side as i64;
        let axis = (Tensor::arange(b, (kind, self.device())) + 0.5) / side as f64 - 0.5;
        let axis = axis * self.cube_side;
        let grids = Tensor::meshgrid_indexing(&[&axis, &axis, &axis], "ij");
        let offsets = Tensor::stack(&grids, -1).view([b * b * b, 3]);
        offsets + self.centre_tensor()
    }

    /// World points `[.., 3]` -> cube-normalized units (`[-1, 1]` over the cube) `[.., 3]`.
    pub fn to_cube_units(&self, world: &Tensor) -> Tensor {
        (world - self.centre_tensor()) / (self.cube_side / 2.0)
    }

    fn centre_tensor(&self) -> Tensor {
        Tensor::from_slice(&self.cube_centre)
            .to_kind(self.k.kind())
            .to_device(self.device())
    }

    /// Fraction of a coarse grid of cube points each camera sees (in front, inside the
    /// image, with `geometry::Camera::project`); an error when no camera sees any of them.
    pub fn check_cube_visibility(&self) -> Result<Vec<f64>, ModelError> {
        let n = VISIBILITY_SAMPLES;
        let points: Vec<Point3<f64>> = (0..n * n * n)
            .map(|i| {
                let coord = |j: usize, axis: usize| {
                    self.cube_centre[axis] + self.cube_side * ((j as f64 + 0.5) / n as f64 - 0.5)
                };
                Point3::new(coord(i / (n * n), 0), coord(i / n % n, 1), coord(i % n, 2))
            })
            .collect();
        let fractions: Vec<f64> = self
            .rig
            .cameras()
            .iter()
            .map(|c| points.iter().filter(|p| sees(c, p)).count() as f64 / points.len() as f64)
            .collect();
        if fractions.iter().all(|&f| f == 0.0) {
            return Err(ModelError::CubeNotVisible {
                centre: self.cube_centre,
                side: self.cube_side,
                detail: format!(
                    "none of {} sampled cube points projects into any image",
                    n * n * n
                ),
            });
        }
        Ok(fractions)
    }
}

/// True when `camera` images `point` inside its frame, within the radius where its radial
/// distortion is monotonic (the rule `project::project_points` applies).
fn sees(camera: &Camera, point: &Point3<f64>) -> bool {
    let [w, h] = camera.size;
    let Some(n) = camera.normalized_of(point) else {
        return false;
    };
    let Distortion::Pinhole([k1, k2, _, _, k3]) = camera.distortion else {
        return false;
    };
    let r2 = n.norm_squared();
    if 1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + r2 * 7.0 * k3)) <= 0.0 {
        return false;
    }
    camera.project(point).is_some_and(|p| {
        (-0.5..=w as f64 - 0.5).contains(&p.x) && (-0.5..=h as f64 - 0.5).contains(&p.y)
    })
}

/// The intrinsics A K, where A is `geometry::pixel`'s pixel -> normalized map of this image.
fn normalizing_intrinsics(camera: &Camera) -> Matrix3<f64> {
    let affine = |extent: u32| {
        let offset = pixel_to_normalized(0.0, extent);
        (pixel_to_normalized(1.0, extent) - offset, offset)
    };
    let ((ax, bx), (ay, by)) = (affine(camera.width()), affine(camera.height()));
    Matrix3::new(ax, 0.0, bx, 0.0, ay, by, 0.0, 0.0, 1.0) * camera.k
}

/// Rejects cameras the tensor model cannot use, naming the camera and the problem.
fn check_camera(camera: &Camera) -> Result<(), ModelError> {
    let fail = |problem: String| {
        Err(ModelError::Camera {
            camera: camera.name.clone(),
            problem,
        })
    };
    let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
    if !finite(camera.k.as_slice()) {
        return fail(format!(
            "intrinsic matrix has a non-finite entry: {:?}",
            camera.k
        ));
    }
    if !finite(camera.r.as_slice()) || !finite(camera.t.as_slice()) {
        return fail("rotation or translation has a non-finite entry".into());
    }
    if !finite(&camera.distortion.coefficients()) {
        return fail("distortion has a non-finite coefficient".into());
    }
    if let Distortion::Fisheye(_) = camera.distortion {
        return fail("fisheye distortion is not supported by the volumetric model".into());
    }
    if camera.size.contains(&0) {
        return fail("image size is zero".into());
    }
    let k = &camera.k;
    if k[(2, 0)] != 0.0 || k[(2, 1)] != 0.0 || k[(2, 2)] != 1.0 || k[(1, 0)] != 0.0 {
        return fail("intrinsic matrix is not upper triangular with last row [0, 0, 1]".into());
    }
    if !(k[(0, 0)] > 0.0 && k[(1, 1)] > 0.0) {
        return fail("focal lengths must be positive".into());
    }
    let orthogonality = (camera.r * camera.r.transpose() - Matrix3::identity()).amax();
    if orthogonality > ROTATION_TOLERANCE || camera.r.determinant() < 0.0 {
        return fail(format!(
            "R is not a rotation (|R R^T - I| = {orthogonality:.2e})"
        ));
    }
    Ok(())
}

/// Row-major entries of a 3x3 matrix.
fn row_major(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
        .collect()
}
