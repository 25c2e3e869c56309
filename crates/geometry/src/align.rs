//! Least-squares alignment of point sets: similarity (Umeyama: scale, rotation, translation)
//! and rigid (Kabsch), reflections excluded. Allocation-free: one 3x3 SVD per call.

use nalgebra::{Matrix3, Point3, Vector3};

/// The map x -> scale * rotation * x + translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// Uniform scale, > 0 for a non-degenerate fit.
    pub scale: f64,
    /// Proper rotation (orthonormal, det +1).
    pub rotation: Matrix3<f64>,
    /// Translation, in target units.
    pub translation: Vector3<f64>,
}

impl Similarity {
    /// The identity map.
    pub fn identity() -> Similarity {
        Similarity {
            scale: 1.0,
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// Maps one point: scale * rotation * p + translation.
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.scale * (self.rotation * p.coords) + self.translation)
    }
}

/// The similarity minimizing sum_i |s R x_i + t - y_i|^2 with det R = +1 (Umeyama 1991).
///
/// `None` when the slices differ in length, are empty, hold a non-finite coordinate, or the
/// source points all coincide. For collinear sources the rotation about their line is not
/// determined; one minimizer is returned.
pub fn similarity_align(source: &[Point3<f64>], target: &[Point3<f64>]) -> Option<Similarity> {
    let moments = Moments::of(source, target)?;
    if moments.source_variance <= f64::MIN_POSITIVE {
        return None;
    }
    let (rotation, trace) = proper_rotation(&moments.covariance)?;
    let scale = trace / moments.source_variance;
    let translation = moments.target_mean - scale * (rotation * moments.source_mean);
    Some(Similarity {
        scale,
        rotation,
        translation,
    })
}

/// The rigid motion (scale 1) minimizing sum_i |R x_i + t - y_i|^2 with det R = +1 (Kabsch).
///
/// `None` when the slices differ in length, are empty or hold a non-finite coordinate.
pub fn rigid_align(source: &[Point3<f64>], target: &[Point3<f64>]) -> Option<Similarity> {
    let moments = Moments::of(source, target)?;
    let (rotation, _) = proper_rotation(&moments.covariance)?;
    let translation = moments.target_mean - rotation * moments.source_mean;
    Some(Similarity {
        scale: 1.0,
        rotation,
        translation,
    })
}

/// Means, source variance and cross-covariance of two paired point sets.
struct Moments {
    source_mean: Vector3<f64>,
    target_mean: Vector3<f64>,
    /// mean_i |x_i - mean(x)|^2
    source_variance: f64,
    /// mean_i (y_i - mean(y)) (x_i - mean(x))^T
    covariance: Matrix3<f64>,
}

impl Moments {
    fn of(source: &[Point3<f64>], target: &[Point3<f64>]) -> Option<Moments> {
        if source.len() != target.len() || source.is_empty() {
            return None;
        }
        let n = source.len() as f64;
        let mean = |points: &[Point3<f64>]| {
            points
                .iter()
                .fold(Vector3::zeros(), |sum, p| sum + p.coords)
                / n
        };
        let (source_mean, target_mean) = (mean(source), mean(target));
        let mut source_variance = 0.0;
        let mut covariance = Matrix3::zeros();
        for (x, y) in source.iter().zip(target) {
            let (dx, dy) = (x.coords - source_mean, y.coords - target_mean);
            source_variance += dx.norm_squared();
            covariance += dy * dx.transpose();
        }
        let moments = Moments {
            source_mean,
            target_mean,
            source_variance: source_variance / n,
            covariance: covariance / n,
        };
        let finite = moments.covariance.iter().all(|v| v.is_finite())
            && moments.source_mean.iter().all(|v| v.is_finite())
            && moments.target_mean.iter().all(|v| v.is_finite())
            && moments.source_variance.is_finite();
        finite.then_some(moments)
    }
}

/// The proper rotation R maximizing trace(R^T covariance), and that maximum (trace(D S)).
fn proper_rotation(covariance: &Matrix3<f64>) -> Option<(Matrix3<f64>, f64)> {
    let svd = covariance.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut signs = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        // Flip the axis of the smallest singular value: the best proper rotation.
        signs[svd.singular_values.imin()] = -1.0;
    }
    let rotation = u * Matrix3::from_diagonal(&signs) * v_t;
    Some((rotation, svd.singular_values.dot(&signs)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn cloud() -> Vec<Point3<f64>> {
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.2, -0.3),
            Point3::new(-0.4, 2.0, 0.5),
            Point3::new(0.3, -0.7, 1.9),
            Point3::new(2.2, 1.1, 0.4),
        ]
    }

    #[test]
    fn recovers_a_known_similarity() {
        let truth = Similarity {
            scale: 2.5,
            rotation: *Rotation3::from_euler_angles(0.3, -1.1, 2.0).matrix(),
            translation: Vector3::new(10.0, -3.0, 7.0),
        };
        let source = cloud();
        let target: Vec<_> = source.iter().map(|p| truth.apply(p)).collect();
        let fit = similarity_align(&source, &target).unwrap();
        assert!((fit.scale - 2.5).abs() < 1e-12);
        assert!((fit.rotation - truth.rotation).norm() < 1e-12);
        assert!((fit.translation - truth.translation).norm() < 1e-11);
    }

    #[test]
    fn a_mirrored_target_gets_a_proper_rotation() {
        let source = cloud();
        let target: Vec<_> = source.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
        let fit = similarity_align(&source, &target).unwrap();
        assert!((fit.rotation.determinant() - 1.0).abs() < 1e-12);
        let rigid = rigid_align(&source, &target).unwrap();
        assert!((rigid.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_input_gives_none() {
        let p = cloud();
        assert!(similarity_align(&p, &p[..4]).is_none());
        assert!(similarity_align(&[], &[]).is_none());
        assert!(similarity_align(&[p[1], p[1]], &[p[0], p[2]]).is_none());
        let mut bad = p.clone();
        bad[2].y = f64::NAN;
        assert!(similarity_align(&bad, &p).is_none());
        assert!(rigid_align(&p, &bad).is_none());
    }

    #[test]
    fn rigid_alignment_keeps_scale_one() {
        let source = cloud();
        let rotation = *Rotation3::from_euler_angles(-0.5, 0.2, 0.9).matrix();
        let target: Vec<_> = source
            .iter()
            .map(|p| Point3::from(rotation * p.coords + Vector3::new(1.0, 2.0, 3.0)))
            .collect();
        let fit = rigid_align(&source, &target).unwrap();
        assert_eq!(fit.scale, 1.0);
        assert!((fit.rotation - rotation).norm() < 1e-12);
        assert!((fit.apply(&source[3]) - target[3]).norm() < 1e-12);
    }
}
