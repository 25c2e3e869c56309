//! The one place where a `geometry::Rig` becomes camera tensors for the network: the rig is
//! resized to the square model input with `Rig::resized`, checked (`geometry::Camera::validate`,
//! pinhole distortion, a cube some camera sees), and the cube of the volumetric bottleneck is
//! set; a batch whose samples come from several sessions (calibrations) or cubes stacks them.

use crate::ModelError;
use geometry::nalgebra::{Matrix3, Point3};
use geometry::pixel::{inside_image, pixel_to_normalized};
use geometry::{Camera, Distortion, Rig};
use tch::{Device, Kind, Tensor};

/// Camera matrices of V views at the model input size and the cube of the volume, for S
/// samples: S = 1 (one rig and cube for the whole batch, broadcast over N) or S = N (each
/// multi-view sample its own session's cameras and its own cube; see [`CameraTensors::cat`]).
#[derive(Debug)]
pub struct CameraTensors {
    /// Camera names of the first sample, in rig order (view order of every `[.., V, ..]`
    /// tensor).
    pub names: Vec<String>,
    /// `[S, V, 3, 3]` intrinsics in pixels of the resized image.
    pub k: Tensor,
    /// `[S, V, 3, 3]` intrinsics mapping distorted camera coordinates straight to normalized
    /// image coordinates (`geometry::pixel`, align_corners = false) of the resized image.
    pub k_normalized: Tensor,
    /// `[S, V, 3, 3]` rotations world -> camera.
    pub r: Tensor,
    /// `[S, V, 3]` translations world -> camera.
    pub t: Tensor,
    /// `[S, V, 5]` OpenCV pinhole distortion `[k1, k2, p1, p2, k3]`.
    pub distortion: Tensor,
    /// `[S, 3]` cube centres in world units.
    pub cube_centres: Tensor,
    /// Resized image size `[width, height]` (the square model input).
    pub image_size: [u32; 2],
    /// Cube side in world units (the same for every sample).
    pub cube_side: f64,
    /// Per sample: the resized rig and the cube centre the tensors were built from.
    pub samples: Vec<(Rig, [f64; 3])>,
}

/// Cube samples per side used by [`CameraTensors::check_cube_visibility`].
const VISIBILITY_SAMPLES: usize = 8;

impl CameraTensors {
    /// Resizes `rig` to `input_size` x `input_size`, checks every camera and the cube, and
    /// builds the float tensors of one sample (S = 1) on `device`.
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
            return Err(ModelError::ZeroInputSize);
        }
        if !(cube_side.is_finite() && cube_side > 0.0) || cube_centre.iter().any(|c| !c.is_finite())
        {
            return Err(ModelError::InvalidCube {
                centre: cube_centre,
                side: cube_side,
            });
        }
        rig.cameras().iter().try_for_each(check_camera)?;
        let resized = rig.resized(input_size, input_size);
        let tensors = Self::build(vec![(resized, cube_centre)], cube_side, Kind::Float, device);
        tensors.check_cube_visibility()?;
        Ok(tensors)
    }

    /// The samples of `parts` one after the other (S = the sum of theirs): a batch whose
    /// samples come from different sessions or cubes. Every part must have the same views,
    /// image size and cube side.
    pub fn cat(parts: &[&CameraTensors]) -> Result<Self, ModelError> {
        let first = parts.first().ok_or(ModelError::NoCameras)?;
        if let Some(other) = parts.iter().find(|p| {
            p.views() != first.views()
                || p.image_size != first.image_size
                || p.cube_side != first.cube_side
        }) {
            return Err(ModelError::CamerasDiffer {
                first: (first.views(), first.image_size, first.cube_side),
                other: (other.views(), other.image_size, other.cube_side),
            });
        }
        let cat = |pick: fn(&CameraTensors) -> &Tensor| {
            Tensor::cat(&parts.iter().map(|p| pick(p)).collect::<Vec<_>>(), 0)
        };
        Ok(CameraTensors {
            names: first.names.clone(),
            k: cat(|c| &c.k),
            k_normalized: cat(|c| &c.k_normalized),
            r: cat(|c| &c.r),
            t: cat(|c| &c.t),
            distortion: cat(|c| &c.distortion),
            cube_centres: cat(|c| &c.cube_centres),
            image_size: first.image_size,
            cube_side: first.cube_side,
            samples: parts.iter().flat_map(|p| p.samples.clone()).collect(),
        })
    }

    /// These cameras repeated to `n` samples (S = 1 only; S = n is returned as it is).
    pub fn expand_to(&self, n: usize) -> Result<Self, ModelError> {
        match self.sample_count() {
            s if s == n => Self::cat(&[self]),
            1 => Self::cat(&vec![self; n]),
            s => Err(ModelError::CameraSamples {
                samples: s,
                batch: n,
            }),
        }
    }

    /// Tensors of `samples` (rigs already at the model input size) in `kind` on `device`,
    /// computed in float64 from the `geometry` cameras.
    fn build(samples: Vec<(Rig, [f64; 3])>, cube_side: f64, kind: Kind, device: Device) -> Self {
        let s = samples.len() as i64;
        let v = samples[0].0.len() as i64;
        let stack = |values: Vec<f64>, shape: &[i64]| {
            Tensor::from_slice(&values)
                .view(shape)
                .to_kind(kind)
                .to_device(device)
        };
        let cameras = || samples.iter().flat_map(|(rig, _)| rig.cameras().iter());
        let matrices = |f: &dyn Fn(&Camera) -> Matrix3<f64>| {
            stack(
                cameras().flat_map(|c| row_major(&f(c))).collect(),
                &[s, v, 3, 3],
            )
        };
        let first = &samples[0].0.cameras()[0];
        CameraTensors {
            names: samples[0].0.names().iter().map(|n| n.to_string()).collect(),
            k: matrices(&|c| c.k),
            k_normalized: matrices(&normalizing_intrinsics),
            r: matrices(&|c| c.r),
            t: stack(
                cameras().flat_map(|c| c.t.iter().copied()).collect(),
                &[s, v, 3],
            ),
            distortion: stack(
                cameras()
                    .flat_map(|c| c.distortion.coefficients())
                    .collect(),
                &[s, v, 5],
            ),
            cube_centres: stack(samples.iter().flat_map(|(_, c)| *c).collect(), &[s, 3]),
            image_size: [first.width(), first.height()],
            cube_side,
            samples,
        }
    }

    /// Number of views V.
    pub fn views(&self) -> usize {
        self.names.len()
    }

    /// Number of samples S.
    pub fn sample_count(&self) -> usize {
        self.samples.len()
    }

    /// The same cameras with every tensor converted to `kind` (e.g. `Kind::Double` for
    /// gradient checks).
    pub fn to_kind(&self, kind: Kind) -> Self {
        Self::build(self.samples.clone(), self.cube_side, kind, self.device())
    }

    /// Device of the tensors.
    pub fn device(&self) -> Device {
        self.k.device()
    }

    /// The distortion coefficients `[k1, k2, p1, p2, k3]`, each `[S, V, 1]` (to broadcast over
    /// `[N, V, P]` points).
    pub fn distortion_terms(&self) -> [Tensor; 5] {
        let (s, v) = (self.sample_count() as i64, self.views() as i64);
        [0, 1, 2, 3, 4].map(|i| self.distortion.select(2, i).view([s, v, 1]))
    }

    /// `[S, V, 3]` each sample's cube centre in each view's camera coordinates (`R c + t`).
    pub fn cube_centres_in_cameras(&self) -> Tensor {
        let s = self.sample_count() as i64;
        let centre = self.cube_centres.view([s, 1, 3, 1]);
        self.r.matmul(&centre).squeeze_dim(-1) + &self.t
    }

    /// Entry (i, j) of `k_normalized`, `[S, V, 1]` (to broadcast over `[N, V, P]` points).
    pub fn k_normalized_entry(&self, i: i64, j: i64) -> Tensor {
        let (s, v) = (self.sample_count() as i64, self.views() as i64);
        self.k_normalized.select(2, i).select(2, j).view([s, v, 1])
    }

    /// `[S, B^3, 3]` world coordinates of the voxel centres of each sample's `side`^3 cube.
    /// Voxel (ix, iy, iz) is flat index `(ix * B + iy) * B + iz` and sits at dims (2, 3, 4) of
    /// a `[N, C, B, B, B]` volume; its centre is `centre + cube_side * ((i + 0.5) / B - 0.5)`
    /// per axis.
    pub fn voxel_centres(&self, side: usize) -> Tensor {
        let kind = self.k.kind();
        let b = side as i64;
        let axis = (Tensor::arange(b, (kind, self.device())) + 0.5) / side as f64 - 0.5;
        let axis = axis * self.cube_side;
        let grids = Tensor::meshgrid_indexing(&[&axis, &axis, &axis], "ij");
        let offsets = Tensor::stack(&grids, -1).view([1, b * b * b, 3]);
        offsets + self.cube_centres.unsqueeze(1)
    }

    /// World points `[N, P, 3]` -> cube-normalized units (`[-1, 1]` over each sample's cube).
    pub fn to_cube_units(&self, world: &Tensor) -> Tensor {
        (world - self.cube_centres.unsqueeze(1)) / (self.cube_side / 2.0)
    }

    /// Per camera of the first sample, the fraction of a coarse grid of cube points it sees
    /// (in front, inside the image, with `geometry::Camera::project`); an error when no camera
    /// of some sample sees any of them.
    pub fn check_cube_visibility(&self) -> Result<Vec<f64>, ModelError> {
        let mut first = None;
        for (rig, centre) in &self.samples {
            let fractions = visible_fractions(rig, centre, self.cube_side);
            if fractions.iter().all(|&f| f == 0.0) {
                let n = VISIBILITY_SAMPLES;
                return Err(ModelError::CubeNotVisible {
                    centre: *centre,
                    side: self.cube_side,
                    detail: format!(
                        "none of {} sampled cube points projects into any image",
                        n * n * n
                    ),
                });
            }
            first.get_or_insert(fractions);
        }
        Ok(first.unwrap_or_default())
    }
}

/// The fraction of a coarse grid of points of the cube (`centre`, `side`) each camera sees.
fn visible_fractions(rig: &Rig, centre: &[f64; 3], side: f64) -> Vec<f64> {
    let n = VISIBILITY_SAMPLES;
    let points: Vec<Point3<f64>> = (0..n * n * n)
        .map(|i| {
            let coord =
                |j: usize, axis: usize| centre[axis] + side * ((j as f64 + 0.5) / n as f64 - 0.5);
            Point3::new(coord(i / (n * n), 0), coord(i / n % n, 1), coord(i % n, 2))
        })
        .collect();
    rig.cameras()
        .iter()
        .map(|c| points.iter().filter(|p| sees(c, p)).count() as f64 / points.len() as f64)
        .collect()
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
    camera
        .project(point)
        .is_some_and(|p| inside_image(p.x, p.y, [w, h]))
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

/// Rejects cameras the tensor model cannot use: those `geometry::Camera::validate` refuses
/// (the project's one camera check: size, finite numbers, K's structure, R a rotation), and
/// fisheye lenses (the volumetric model projects with pinhole distortion only). Where the
/// pinhole distortion stops being monotonic is handled per point (`sees`,
/// `project::project_points`), not here.
fn check_camera(camera: &Camera) -> Result<(), ModelError> {
    camera.validate()?;
    if let Distortion::Fisheye(_) = camera.distortion {
        return Err(ModelError::Camera {
            camera: camera.name.clone(),
            problem: "fisheye distortion is not supported by the volumetric model".into(),
        });
    }
    Ok(())
}

/// Row-major entries of a 3x3 matrix.
fn row_major(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
        .collect()
}
