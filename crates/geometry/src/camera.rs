//! The project's one camera model: OpenCV convention, world -> camera (x_c = R X + t),
//! pixel = K * distort(x_c.xy / x_c.z).

use crate::distortion::Distortion;
use crate::error::GeometryError;
use crate::pixel::rescale_pixel;
use nalgebra::{Matrix3, Matrix3x4, Point2, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Largest accepted deviation of a rotation from orthonormality (max |R^T R - I|, |det R - 1|):
/// the one tolerance of [`Camera::validate`], so of every camera the project reads or uses.
pub const ROTATION_TOLERANCE: f64 = 1e-5;

/// Largest accepted magnitude of a radial distortion coefficient (pinhole k1, k2, k3 and
/// fisheye k1..k4). Real lenses stay well inside (|k1| is usually below 1); a value beyond
/// this is a misplaced field or a corrupt file, and would send projections to infinity.
pub const MAX_RADIAL_COEFFICIENT: f64 = 100.0;

/// Largest accepted magnitude of a tangential (decentering) coefficient p1, p2: real lenses
/// have |p| below 0.01.
pub const MAX_TANGENTIAL_COEFFICIENT: f64 = 1.0;

/// Largest accepted focal length, in multiples of the image's longest side.
pub const MAX_FOCAL_PER_PIXEL: f64 = 1e4;

/// Why a distortion's coefficients cannot come from a real lens, naming the coefficient.
fn implausible_distortion(distortion: &Distortion) -> Option<String> {
    let (names, limits): (&[&str], &[f64]) = match distortion {
        Distortion::Pinhole(_) => (
            &["k1", "k2", "p1", "p2", "k3"],
            &[
                MAX_RADIAL_COEFFICIENT,
                MAX_RADIAL_COEFFICIENT,
                MAX_TANGENTIAL_COEFFICIENT,
                MAX_TANGENTIAL_COEFFICIENT,
                MAX_RADIAL_COEFFICIENT,
            ],
        ),
        Distortion::Fisheye(_) => (&["k1", "k2", "k3", "k4"], &[MAX_RADIAL_COEFFICIENT; 4]),
    };
    let model = match distortion {
        Distortion::Pinhole(_) => "pinhole",
        Distortion::Fisheye(_) => "fisheye",
    };
    distortion
        .coefficients()
        .iter()
        .zip(names.iter().zip(limits))
        .find(|(value, (_, limit))| value.abs() > **limit)
        .map(|(value, (name, limit))| {
            format!(
                "{name} = {value:e} is implausible for a real lens ({model} coefficient {name} \
                 must be within +-{limit}); check the field order and the file"
            )
        })
}

/// A calibrated, static camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Name used to match the camera to its video (e.g. `cam_1`, `Camera3`).
    pub name: String,
    /// Image size in pixels, `[width, height]`.
    pub size: [u32; 2],
    /// Intrinsic matrix; its last row is `[0, 0, 1]`.
    pub k: Matrix3<f64>,
    /// Lens distortion, applied to normalized camera coordinates.
    pub distortion: Distortion,
    /// Rotation world -> camera (orthonormal, det +1).
    pub r: Matrix3<f64>,
    /// Translation world -> camera, in world units.
    pub t: Vector3<f64>,
}

impl Camera {
    /// Checks that the camera is usable: positive size, finite numbers (K, distortion, R, t),
    /// K upper triangular with last row `[0, 0, 1]` and positive focal lengths, R orthonormal
    /// with det +1 (within [`ROTATION_TOLERANCE`]), distortion coefficients a real lens can have
    /// ([`MAX_RADIAL_COEFFICIENT`], [`MAX_TANGENTIAL_COEFFICIENT`]) and a focal length under
    /// [`MAX_FOCAL_PER_PIXEL`] times the longest side. The project's one camera check: every
    /// calibration reader runs it on the cameras it reads, and so should any code that takes
    /// cameras from elsewhere. The error names the camera and the field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let invalid = |field: &'static str, problem: String| GeometryError::InvalidCamera {
            camera: self.name.clone(),
            field,
            problem,
        };
        if self.size.contains(&0) {
            return Err(invalid(
                "size",
                format!("{:?} is not a positive [width, height]", self.size),
            ));
        }
        if !self.k.iter().all(|v| v.is_finite()) {
            return Err(invalid("k", "holds a non-finite number".into()));
        }
        let last_row = [self.k[(2, 0)], self.k[(2, 1)], self.k[(2, 2)]];
        if last_row != [0.0, 0.0, 1.0] {
            let hint = if last_row[2] == 1.0 && self.k[(0, 2)] == 0.0 && self.k[(1, 2)] == 0.0 {
                " (a transposed, row-vector K?)"
            } else {
                ""
            };
            return Err(invalid(
                "k",
                format!("last row is {last_row:?}, not [0, 0, 1]{hint}"),
            ));
        }
        if self.k[(1, 0)] != 0.0 || !(self.k[(0, 0)] > 0.0 && self.k[(1, 1)] > 0.0) {
            return Err(invalid(
                "k",
                "needs positive fx, fy and K[1][0] = 0 (upper triangular)".into(),
            ));
        }
        if !self.distortion.coefficients().iter().all(|v| v.is_finite()) {
            return Err(invalid("distortion", "holds a non-finite number".into()));
        }
        if let Some(problem) = implausible_distortion(&self.distortion) {
            return Err(invalid("distortion", problem));
        }
        let longest_side = f64::from(self.size[0].max(self.size[1]));
        if self.k[(0, 0)].max(self.k[(1, 1)]) > MAX_FOCAL_PER_PIXEL * longest_side {
            return Err(invalid(
                "k",
                format!(
                    "focal length {:e} px is implausible for a {}x{} image (over {MAX_FOCAL_PER_PIXEL:e} \
                     times its longest side, a field of view under 0.01 degree)",
                    self.k[(0, 0)].max(self.k[(1, 1)]),
                    self.size[0],
                    self.size[1]
                ),
            ));
        }
        if !self.r.iter().all(|v| v.is_finite()) {
            return Err(invalid("r", "holds a non-finite number".into()));
        }
        let off = (self.r.transpose() * self.r - Matrix3::identity()).amax();
        if off > ROTATION_TOLERANCE {
            return Err(invalid(
                "r",
                format!("is not orthonormal (|R^T R - I| = {off:.1e})"),
            ));
        }
        let det = self.r.determinant();
        if (det - 1.0).abs() > ROTATION_TOLERANCE {
            return Err(invalid("r", format!("has determinant {det:.6}, not +1")));
        }
        if !self.t.iter().all(|v| v.is_finite()) {
            return Err(invalid("t", "holds a non-finite number".into()));
        }
        Ok(())
    }

    /// The same camera with world units multiplied by `factor` (t scales, K and R do not).
    pub fn scaled(&self, factor: f64) -> Camera {
        Camera {
            t: self.t * factor,
            ..self.clone()
        }
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.size[0]
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.size[1]
    }

    /// World point -> camera coordinates.
    pub fn to_camera(&self, world: &Point3<f64>) -> Vector3<f64> {
        self.r * world.coords + self.t
    }

    /// Camera centre in world coordinates, -R^T t.
    pub fn centre(&self) -> Point3<f64> {
        Point3::from(-(self.r.transpose() * self.t))
    }

    /// This camera turned about its own centre by the rotation vector `turn` (radians, in
    /// camera coordinates) and its centre moved by `shift` (world units); intrinsics kept.
    pub fn turned_and_moved(&self, turn: &Vector3<f64>, shift: &Vector3<f64>) -> Camera {
        let r = crate::rotation::rodrigues_to_matrix(turn) * self.r;
        let centre = self.centre().coords + shift;
        Camera {
            r,
            t: -(r * centre),
            ..self.clone()
        }
    }

    /// The 3x4 matrix K [R | t] of the undistorted pinhole projection.
    pub fn projection_matrix(&self) -> Matrix3x4<f64> {
        let mut rt = Matrix3x4::zeros();
        rt.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        rt.set_column(3, &self.t);
        self.k * rt
    }

    /// Distorted pixel of a world point; `None` when the point is on or behind the image plane.
    pub fn project(&self, world: &Point3<f64>) -> Option<Point2<f64>> {
        let normalized = self.normalized_of(world)?;
        Some(self.normalized_to_image(self.distortion.distort(normalized)))
    }

    /// Pixel of a world point ignoring lens distortion (the ideal pinhole image).
    pub fn project_undistorted(&self, world: &Point3<f64>) -> Option<Point2<f64>> {
        Some(self.normalized_to_image(self.normalized_of(world)?))
    }

    /// Ideal normalized camera coordinates (x / z, y / z) of a world point in front of the camera.
    pub fn normalized_of(&self, world: &Point3<f64>) -> Option<Vector2<f64>> {
        let c = self.to_camera(world);
        (c.z > 0.0).then(|| Vector2::new(c.x / c.z, c.y / c.z))
    }

    /// Normalized camera coordinates -> pixel through K.
    pub fn normalized_to_image(&self, n: Vector2<f64>) -> Point2<f64> {
        let p = self.k * Vector3::new(n.x, n.y, 1.0);
        Point2::new(p.x / p.z, p.y / p.z)
    }

    /// Pixel -> normalized camera coordinates through K^-1 (no undistortion).
    pub fn image_to_normalized(&self, pixel: &Point2<f64>) -> Vector2<f64> {
        let k_inv = self.k.try_inverse().unwrap_or_else(Matrix3::identity);
        let p = k_inv * Vector3::new(pixel.x, pixel.y, 1.0);
        Vector2::new(p.x / p.z, p.y / p.z)
    }

    /// Distorted pixel -> the ideal normalized camera coordinates of its ray (iterative).
    pub fn undistort_to_normalized(&self, pixel: &Point2<f64>) -> Vector2<f64> {
        self.distortion.undistort(self.image_to_normalized(pixel))
    }

    /// Distorted pixel -> the pixel the same ray has in the ideal (undistorted) image.
    pub fn undistort_pixel(&self, pixel: &Point2<f64>) -> Point2<f64> {
        self.normalized_to_image(self.undistort_to_normalized(pixel))
    }

    /// The world ray through a distorted pixel: (camera centre, unit direction).
    pub fn ray(&self, pixel: &Point2<f64>) -> (Point3<f64>, Vector3<f64>) {
        let n = self.undistort_to_normalized(pixel);
        let direction = self.r.transpose() * Vector3::new(n.x, n.y, 1.0);
        (self.centre(), direction.normalize())
    }

    /// The same camera for the image resampled to `width` x `height` (half-pixel-centre
    /// resampling): f scales with the size, the principal point moves by [`rescale_pixel`].
    pub fn resized(&self, width: u32, height: u32) -> Camera {
        let (sx, sy) = (
            width as f64 / self.width() as f64,
            height as f64 / self.height() as f64,
        );
        let mut k = self.k;
        k[(0, 0)] *= sx;
        k[(0, 1)] *= sx;
        k[(0, 2)] = rescale_pixel(self.k[(0, 2)], self.width(), width);
        k[(1, 1)] *= sy;
        k[(1, 2)] = rescale_pixel(self.k[(1, 2)], self.height(), height);
        Camera {
            size: [width, height],
            k,
            ..self.clone()
        }
    }

    /// The same camera for the `width` x `height` window whose top-left pixel is (`x0`, `y0`)
    /// of this image; the window may extend past the image (negative or large offsets: the
    /// pixels there are outside what was recorded).
    pub fn cropped(&self, x0: i64, y0: i64, width: u32, height: u32) -> Camera {
        let mut k = self.k;
        k[(0, 2)] -= x0 as f64;
        k[(1, 2)] -= y0 as f64;
        Camera {
            size: [width, height],
            k,
            ..self.clone()
        }
    }

    /// Camera looking from `eye` at `target`, image y pointing along world -`up` (OpenCV).
    pub fn look_at(
        name: &str,
        size: [u32; 2],
        k: Matrix3<f64>,
        eye: Point3<f64>,
        target: Point3<f64>,
        up: Vector3<f64>,
    ) -> Camera {
        let forward = (target - eye).normalize();
        let right = forward.cross(&up).normalize();
        let down = forward.cross(&right);
        let r = Matrix3::from_rows(&[right.transpose(), down.transpose(), forward.transpose()]);
        Camera {
            name: name.to_string(),
            size,
            k,
            distortion: Distortion::default(),
            r,
            t: -(r * eye.coords),
        }
    }
}

/// Intrinsic matrix from focal lengths and principal point, zero skew.
pub fn intrinsics(fx: f64, fy: f64, cx: f64, cy: f64) -> Matrix3<f64> {
    Matrix3::new(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pixel::pixel_to_normalized;

    fn test_camera() -> Camera {
        let mut camera = Camera::look_at(
            "cam_1",
            [640, 480],
            intrinsics(500.0, 510.0, 320.5, 239.5),
            Point3::new(1000.0, -800.0, 900.0),
            Point3::new(0.0, 0.0, 50.0),
            Vector3::z(),
        );
        camera.distortion = Distortion::Pinhole([-0.2, 0.05, 0.001, -0.001, 0.0]);
        camera
    }

    #[test]
    fn target_projects_to_principal_point_and_centre_is_eye() {
        let camera = Camera {
            distortion: Distortion::default(),
            ..test_camera()
        };
        let p = camera.project(&Point3::new(0.0, 0.0, 50.0)).unwrap();
        assert!((p - Point2::new(320.5, 239.5)).norm() < 1e-9);
        assert!((camera.centre() - Point3::new(1000.0, -800.0, 900.0)).norm() < 1e-9);
        assert!((camera.r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_bad_field() {
        assert_eq!(test_camera().validate(), Ok(()));
        let field_of = |camera: Camera| match camera.validate() {
            Err(GeometryError::InvalidCamera { field, .. }) => field,
            Ok(()) => "valid",
        };
        let mut c = test_camera();
        c.k = c.k.transpose();
        assert_eq!(field_of(c.clone()), "k");
        assert!(c.validate().unwrap_err().to_string().contains("transposed"));
        c = test_camera();
        c.k[(0, 0)] = f64::NAN;
        assert_eq!(field_of(c), "k");
        c = test_camera();
        c.r[(0, 0)] *= -1.0;
        assert_eq!(field_of(c), "r");
        c = test_camera();
        c.r = -c.r;
        assert_eq!(field_of(c), "r");
        c = test_camera();
        c.t.y = f64::INFINITY;
        assert_eq!(field_of(c), "t");
        c = test_camera();
        c.size = [0, 480];
        assert_eq!(field_of(c), "size");
        c = test_camera();
        c.distortion = Distortion::Fisheye([0.0, f64::NAN, 0.0, 0.0]);
        assert_eq!(field_of(c), "distortion");
    }

    #[test]
    fn implausible_distortion_and_focal_lengths_are_refused_naming_the_coefficient() {
        let mut c = test_camera();
        c.distortion = Distortion::Pinhole([1e30, 0.0, 0.0, 0.0, 0.0]);
        let error = c.validate().unwrap_err().to_string();
        assert!(
            error.contains("distortion")
                && error.contains("k1 = 1e30")
                && error.contains("implausible"),
            "{error}"
        );
        c.distortion = Distortion::Pinhole([0.1, 0.0, 0.0, 2.0, 0.0]);
        assert!(c.validate().unwrap_err().to_string().contains("p2 = 2e0"));
        c.distortion = Distortion::Fisheye([0.0, 0.0, 0.0, -500.0]);
        assert!(c.validate().unwrap_err().to_string().contains("k4"));
        // Strong but real lenses pass.
        c.distortion = Distortion::Pinhole([-0.45, 0.25, 0.002, -0.001, -0.08]);
        assert_eq!(c.validate(), Ok(()));
        c.distortion = Distortion::Pinhole([0.0; 5]);
        c.k[(0, 0)] = 1e12;
        let error = c.validate().unwrap_err().to_string();
        assert!(
            error.contains("focal length") && error.contains("640x480"),
            "{error}"
        );
    }

    #[test]
    fn rotations_are_accepted_within_the_stated_tolerance() {
        // Scaling R by 1 + e moves R^T R - I by about 2e and det R - 1 by about 3e.
        let scaled = |e: f64| Camera {
            r: test_camera().r * (1.0 + e),
            ..test_camera()
        };
        assert_eq!(scaled(0.3 * ROTATION_TOLERANCE).validate(), Ok(()));
        let error = scaled(0.6 * ROTATION_TOLERANCE).validate().unwrap_err();
        assert!(error.to_string().contains("not orthonormal"), "{error}");
    }

    #[test]
    fn points_behind_the_camera_do_not_project() {
        let camera = test_camera();
        let behind = camera.centre() + (camera.centre() - Point3::new(0.0, 0.0, 50.0));
        assert!(camera.project(&behind).is_none());
    }

    #[test]
    fn ray_through_projection_passes_through_the_point() {
        let camera = test_camera();
        let world = Point3::new(120.0, 60.0, 30.0);
        let (origin, direction) = camera.ray(&camera.project(&world).unwrap());
        let to_point = world - origin;
        let off_ray = to_point - direction * to_point.dot(&direction);
        assert!(off_ray.norm() < 1e-7, "{}", off_ray.norm());
    }

    #[test]
    fn resize_and_crop_commute_with_projection() {
        let camera = test_camera();
        let world = Point3::new(-80.0, 140.0, 10.0);
        let p = camera.project(&world).unwrap();
        let small = camera.resized(160, 120).project(&world).unwrap();
        assert!((pixel_to_normalized(p.x, 640) - pixel_to_normalized(small.x, 160)).abs() < 1e-12);
        assert!((pixel_to_normalized(p.y, 480) - pixel_to_normalized(small.y, 120)).abs() < 1e-12);
        let crop = camera.cropped(100, 50, 300, 200).project(&world).unwrap();
        assert!((crop - (p - Vector2::new(100.0, 50.0))).norm() < 1e-12);
    }
}
