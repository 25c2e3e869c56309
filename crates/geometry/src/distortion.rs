//! Lens distortion models of OpenCV: the pinhole (Brown-Conrady) model and the fisheye model.
//!
//! Both act on normalized camera coordinates (x / z, y / z), before the intrinsic matrix.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Iterations of the undistortion solvers; they stop earlier once converged.
const MAX_ITERATIONS: usize = 100;
/// Convergence threshold on the normalized-coordinate update.
const TOLERANCE: f64 = 1e-15;

/// A lens distortion model with its coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Distortion {
    /// OpenCV's standard model, coefficients `[k1, k2, p1, p2, k3]` (shorter lists pad with 0).
    Pinhole([f64; 5]),
    /// OpenCV's `cv::fisheye` model (as anipose writes with `fisheye = true`): `[k1, k2, k3, k4]`.
    Fisheye([f64; 4]),
}

impl Default for Distortion {
    fn default() -> Self {
        Distortion::Pinhole([0.0; 5])
    }
}

impl Distortion {
    /// Pinhole model from a coefficient list of length 0 to 5, padded with zeros.
    pub fn pinhole_from_slice(coefficients: &[f64]) -> Option<Self> {
        if coefficients.len() > 5 {
            return None;
        }
        let mut k = [0.0; 5];
        k[..coefficients.len()].copy_from_slice(coefficients);
        Some(Distortion::Pinhole(k))
    }

    /// The coefficients in the order OpenCV lists them.
    pub fn coefficients(&self) -> Vec<f64> {
        match self {
            Distortion::Pinhole(k) => k.to_vec(),
            Distortion::Fisheye(k) => k.to_vec(),
        }
    }

    /// True when the model is the identity.
    pub fn is_identity(&self) -> bool {
        self.coefficients().iter().all(|&c| c == 0.0)
    }

    /// Ideal normalized coordinates -> distorted normalized coordinates.
    pub fn distort(&self, p: Vector2<f64>) -> Vector2<f64> {
        match *self {
            Distortion::Pinhole([k1, k2, p1, p2, k3]) => {
                let (x, y) = (p.x, p.y);
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                Vector2::new(
                    x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
                )
            }
            Distortion::Fisheye(k) => {
                let r = p.norm();
                if r < 1e-12 {
                    return p;
                }
                let theta = r.atan();
                p * (fisheye_theta_d(&k, theta) / r)
            }
        }
    }

    /// Distorted normalized coordinates -> ideal normalized coordinates (iterative inverse).
    pub fn undistort(&self, d: Vector2<f64>) -> Vector2<f64> {
        match *self {
            Distortion::Pinhole(_) => {
                // Newton's method on distort(p) = d, starting from p = d.
                let mut p = d;
                for _ in 0..MAX_ITERATIONS {
                    let residual = self.distort(p) - d;
                    let jacobian = self.pinhole_jacobian(p);
                    let Some(step) = jacobian.lu().solve(&residual) else {
                        break;
                    };
                    p -= step;
                    if step.norm() < TOLERANCE {
                        break;
                    }
                }
                p
            }
            Distortion::Fisheye(k) => {
                let theta_d = d.norm();
                if theta_d < 1e-12 {
                    return d;
                }
                // Newton's method on theta_d(theta) = theta_d, as cv::fisheye::undistortPoints.
                let mut theta = theta_d;
                for _ in 0..MAX_ITERATIONS {
                    let t2 = theta * theta;
                    let derivative = 1.0
                        + t2 * (3.0 * k[0]
                            + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
                    let step = (fisheye_theta_d(&k, theta) - theta_d) / derivative;
                    theta -= step;
                    if step.abs() < TOLERANCE {
                        break;
                    }
                }
                d * (theta.tan() / theta_d)
            }
        }
    }

    /// d distort / d p for the pinhole model, at ideal normalized point `p`.
    fn pinhole_jacobian(&self, p: Vector2<f64>) -> nalgebra::Matrix2<f64> {
        let Distortion::Pinhole([k1, k2, p1, p2, k3]) = *self else {
            unreachable!("pinhole_jacobian is only called for the pinhole model")
        };
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        let dxx = radial + x * dradial_dr2 * 2.0 * x + 2.0 * p1 * y + 6.0 * p2 * x;
        let dxy = x * dradial_dr2 * 2.0 * y + 2.0 * p1 * x + 2.0 * p2 * y;
        let dyx = y * dradial_dr2 * 2.0 * x + 2.0 * p1 * x + 2.0 * p2 * y;
        let dyy = radial + y * dradial_dr2 * 2.0 * y + 6.0 * p1 * y + 2.0 * p2 * x;
        nalgebra::Matrix2::new(dxx, dxy, dyx, dyy)
    }
}

/// The fisheye model's distorted angle theta_d for an incidence angle theta.
fn fisheye_theta_d(k: &[f64; 4], theta: f64) -> f64 {
    let t2 = theta * theta;
    theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinhole_undistort_inverts_distort() {
        let model = Distortion::Pinhole([-0.21, 0.05, 0.001, -0.0008, 0.01]);
        for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.45, 0.35), (0.1, 0.5)] {
            let p = Vector2::new(x, y);
            let back = model.undistort(model.distort(p));
            assert!((back - p).norm() < 1e-12, "{p:?} -> {back:?}");
        }
    }

    #[test]
    fn fisheye_undistort_inverts_distort() {
        let model = Distortion::Fisheye([0.05, -0.01, 0.002, -0.0003]);
        for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.9, 0.7), (1.5, 0.2)] {
            let p = Vector2::new(x, y);
            let back = model.undistort(model.distort(p));
            assert!((back - p).norm() < 1e-10, "{p:?} -> {back:?}");
        }
    }

    #[test]
    fn pinhole_jacobian_matches_finite_differences() {
        let model = Distortion::Pinhole([-0.3, 0.1, 0.002, -0.001, 0.02]);
        let p = Vector2::new(0.31, -0.17);
        let jacobian = model.pinhole_jacobian(p);
        let h = 1e-6;
        for axis in 0..2 {
            let mut e = Vector2::zeros();
            e[axis] = h;
            let numeric = (model.distort(p + e) - model.distort(p - e)) / (2.0 * h);
            assert!((numeric - jacobian.column(axis)).norm() < 1e-8);
        }
    }

    #[test]
    fn short_coefficient_lists_pad_with_zeros() {
        let model = Distortion::pinhole_from_slice(&[0.1, 0.2]).unwrap();
        assert_eq!(model, Distortion::Pinhole([0.1, 0.2, 0.0, 0.0, 0.0]));
        assert!(Distortion::pinhole_from_slice(&[0.0; 6]).is_none());
    }
}
