//! Rodrigues (axis * angle) vectors <-> rotation matrices, as OpenCV's `cv::Rodrigues`,
//! accurate near angle 0 and near angle pi.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Rotation matrix of the Rodrigues vector `v` (unit axis times angle in radians).
pub fn rodrigues_to_matrix(v: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = v.norm_squared();
    let theta = theta2.sqrt();
    // R = I + a [v]x + b [v]x^2 with a = sin(t)/t, b = (1 - cos(t))/t^2 (series near 0).
    let (a, b) = if theta < 1e-4 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    let k = v.cross_matrix();
    Matrix3::identity() + k * a + k * k * b
}

/// Rodrigues vector of the rotation matrix `r`; the angle is in [0, pi].
///
/// `r` should be orthonormal with det +1 (see `Camera::validate`); small deviations are
/// absorbed by taking the rotation of the nearest unit quaternion.
pub fn matrix_to_rodrigues(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    // angle = 2 atan2(s, w); v * angle / s, with the series of atan near s = 0.
    let factor = if s < 1e-6 {
        2.0 / w * (1.0 - s * s / (3.0 * w * w))
    } else {
        2.0 * s.atan2(w) / s
    };
    v * factor
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn known_rotations() {
        let quarter_z = rodrigues_to_matrix(&Vector3::new(0.0, 0.0, PI / 2.0));
        let expected = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert!((quarter_z - expected).norm() < 1e-15);
        assert_eq!(rodrigues_to_matrix(&Vector3::zeros()), Matrix3::identity());
        assert_eq!(matrix_to_rodrigues(&Matrix3::identity()), Vector3::zeros());
    }

    #[test]
    fn round_trips_near_zero_and_near_pi() {
        let axis = Vector3::new(0.3, -0.5, 0.81).normalize();
        for angle in [1e-12, 1e-7, 1e-4, 0.5, 2.0, PI - 1e-3, PI - 1e-9, PI] {
            let v = axis * angle;
            let back = matrix_to_rodrigues(&rodrigues_to_matrix(&v));
            // At exactly pi, v and -v are the same rotation.
            let error = if angle == PI {
                (back - v).norm().min((back + v).norm())
            } else {
                (back - v).norm()
            };
            assert!(
                error <= 1e-9 * angle.max(1e-3),
                "angle {angle}: {back:?} vs {v:?}"
            );
        }
    }

    #[test]
    fn agrees_with_the_matrix_exponential_series() {
        let v = Vector3::new(0.4, -0.2, 0.7);
        let k = v.cross_matrix();
        let mut term = Matrix3::identity();
        let mut sum = Matrix3::identity();
        for n in 1..30 {
            term = term * k / n as f64;
            sum += term;
        }
        assert!((rodrigues_to_matrix(&v) - sum).norm() < 1e-14);
    }
}
