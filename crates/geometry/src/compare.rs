//! How far one calibration's cameras are from another's of the same rig: per camera, matched
//! by name, the angle between the orientations, the distance between the centres and the
//! change of focal length and principal point; optionally in the frame of the first after the
//! similarity that best maps the second's camera centres onto the first's (two calibrations
//! of one rig made on different days rarely share their world frame or scale).

use crate::align::{similarity_align, Similarity};
use crate::rotation::matrix_to_rodrigues;
use crate::Rig;
use nalgebra::{Point3, Vector2};

/// How one camera differs between two calibrations.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CameraDifference {
    /// The camera's name.
    pub name: String,
    /// The angle of the rotation between the two orientations, degrees.
    pub rotation_deg: f64,
    /// The distance between the two centres, world units of the first calibration.
    pub centre_distance: f64,
    /// The second's mean focal length over the first's, minus 1 (in pixels of each one's
    /// image; 0 when the images differ in size only by the calibrations' scaling).
    pub focal_change: f64,
    /// How far the principal point moved, pixels of the first's image (the second's scaled
    /// to the first's image size).
    pub principal_point_px: f64,
}

/// The cameras of two calibrations compared.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Each camera both hold, in the first's order.
    pub cameras: Vec<CameraDifference>,
    /// Cameras only one of them holds.
    pub unmatched: Vec<String>,
    /// The map of the second's world onto the first's, when aligned.
    pub alignment: Option<Similarity>,
}

/// Why two calibrations could not be compared.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// No camera name is in both.
    #[error("the calibrations have no camera in common (first: {first}; second: {second})")]
    NothingInCommon {
        /// The first's cameras.
        first: String,
        /// The second's cameras.
        second: String,
    },
    /// Alignment needs three cameras whose centres span a plane.
    #[error(
        "aligning the world frames needs at least 3 common cameras whose centres are not on one \
         line; {common} in common"
    )]
    CannotAlign {
        /// Cameras in common.
        common: usize,
    },
}

/// `second`'s cameras against `first`'s; with `align`, after mapping `second`'s world onto
/// `first`'s by the similarity that best fits their common cameras' centres.
pub fn compare(first: &Rig, second: &Rig, align: bool) -> Result<Comparison, CompareError> {
    let pairs: Vec<_> = first
        .cameras()
        .iter()
        .filter_map(|a| second.get(&a.name).map(|b| (a, b)))
        .collect();
    if pairs.is_empty() {
        return Err(CompareError::NothingInCommon {
            first: first.names().join(", "),
            second: second.names().join(", "),
        });
    }
    let alignment = if align {
        let source: Vec<Point3<f64>> = pairs.iter().map(|(_, b)| b.centre()).collect();
        let target: Vec<Point3<f64>> = pairs.iter().map(|(a, _)| a.centre()).collect();
        let fitted = (pairs.len() >= 3)
            .then(|| similarity_align(&source, &target))
            .flatten()
            .filter(|s| spans_a_plane(&source) && s.scale.is_finite() && s.scale > 0.0);
        Some(fitted.ok_or(CompareError::CannotAlign {
            common: pairs.len(),
        })?)
    } else {
        None
    };
    let map = alignment.unwrap_or_else(Similarity::identity);
    let cameras = pairs
        .iter()
        .map(|(a, b)| {
            // x_b = R_b X_b + t_b with X_b = Q^T (X_a - tau) / s: orientation R_b Q^T in a's
            // world; the centre maps as a point.
            let orientation = b.r * map.rotation.transpose();
            let turn = matrix_to_rodrigues(&(a.r * orientation.transpose()));
            let scale = Vector2::new(
                a.width() as f64 / b.width() as f64,
                a.height() as f64 / b.height() as f64,
            );
            let focal = |k: &nalgebra::Matrix3<f64>, s: Vector2<f64>| {
                0.5 * (k[(0, 0)] * s.x + k[(1, 1)] * s.y)
            };
            let principal = |k: &nalgebra::Matrix3<f64>, s: Vector2<f64>| {
                Vector2::new(k[(0, 2)] * s.x, k[(1, 2)] * s.y)
            };
            let one = Vector2::new(1.0, 1.0);
            CameraDifference {
                name: a.name.clone(),
                rotation_deg: turn.norm().to_degrees(),
                centre_distance: (a.centre() - map.apply(&b.centre())).norm(),
                focal_change: focal(&b.k, scale) / focal(&a.k, one) - 1.0,
                principal_point_px: (principal(&b.k, scale) - principal(&a.k, one)).norm(),
            }
        })
        .collect();
    let unmatched: Vec<String> = first
        .names()
        .into_iter()
        .filter(|n| second.get(n).is_none())
        .chain(
            second
                .names()
                .into_iter()
                .filter(|n| first.get(n).is_none()),
        )
        .map(str::to_string)
        .collect();
    Ok(Comparison {
        cameras,
        unmatched,
        alignment,
    })
}

/// Whether `points` do not all lie on one line (relative to their spread).
fn spans_a_plane(points: &[Point3<f64>]) -> bool {
    let mean = points
        .iter()
        .fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords)
        / points.len() as f64;
    let scatter = points.iter().fold(nalgebra::Matrix3::zeros(), |s, p| {
        let d = p.coords - mean;
        s + d * d.transpose()
    });
    let mut values: Vec<f64> = scatter.symmetric_eigenvalues().iter().copied().collect();
    values.sort_by(f64::total_cmp);
    values[2] > 0.0 && values[1] > 1e-9 * values[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rodrigues_to_matrix;
    use crate::test_rigs::ring;
    use crate::Camera;
    use nalgebra::Vector3;

    #[test]
    fn a_camera_turned_and_moved_is_measured_by_what_moved_it_and_the_others_are_zero() {
        let rig = ring(1000.0);
        let mut cameras = rig.cameras().to_vec();
        let turn = Vector3::new(1.0, 2.0, -1.0).normalize() * 2f64.to_radians();
        cameras[2] = cameras[2].turned_and_moved(&turn, &Vector3::new(18.0, 0.0, 24.0));
        cameras[3].k[(0, 2)] += 3.0;
        cameras[3].k[(1, 2)] -= 4.0;
        cameras[3].k[(0, 0)] *= 1.02;
        cameras[3].k[(1, 1)] *= 1.02;
        let other = Rig::new(cameras).unwrap();
        let comparison = compare(&rig, &other, false).unwrap();
        let c = &comparison.cameras;
        assert!(
            (c[2].rotation_deg - 2.0).abs() < 1e-9 && (c[2].centre_distance - 30.0).abs() < 1e-9
        );
        assert!(
            (c[3].principal_point_px - 5.0).abs() < 1e-9
                && (c[3].focal_change - 0.02).abs() < 1e-12
        );
        for d in [&c[0], &c[1]] {
            assert!(
                d.rotation_deg < 1e-9 && d.centre_distance < 1e-9 && d.principal_point_px == 0.0
            );
        }
        assert!(comparison.unmatched.is_empty() && comparison.alignment.is_none());
    }

    #[test]
    fn a_rig_in_another_world_frame_and_unit_agrees_once_aligned() {
        let rig = ring(1000.0);
        // The same rig in metres, in a world turned by 30 degrees and shifted.
        let turn = rodrigues_to_matrix(&Vector3::new(0.0, 0.0, 30f64.to_radians()));
        let shift = Vector3::new(0.4, -1.2, 0.1);
        let cameras: Vec<Camera> = rig
            .cameras()
            .iter()
            .map(|c| {
                let r = c.r * turn.transpose();
                let centre = turn * c.centre().coords * 0.001 + shift;
                Camera {
                    r,
                    t: -(r * centre),
                    ..c.clone()
                }
            })
            .collect();
        let other = Rig::new(cameras).unwrap();
        let raw = compare(&rig, &other, false).unwrap();
        assert!(raw
            .cameras
            .iter()
            .all(|d| d.rotation_deg > 29.0 && d.centre_distance > 100.0));
        let aligned = compare(&rig, &other, true).unwrap();
        let map = aligned.alignment.unwrap();
        assert!((map.scale - 1000.0).abs() < 1e-6, "{}", map.scale);
        for d in &aligned.cameras {
            assert!(d.rotation_deg < 1e-6 && d.centre_distance < 1e-6, "{d:?}");
        }
    }

    #[test]
    fn cameras_in_one_only_are_listed_and_too_few_to_align_refused() {
        let rig = ring(1000.0);
        let two = Rig::new(rig.cameras()[..2].to_vec()).unwrap();
        let comparison = compare(&rig, &two, false).unwrap();
        assert_eq!(comparison.cameras.len(), 2);
        assert_eq!(comparison.unmatched, vec!["cam_2", "cam_3"]);
        assert_eq!(
            compare(&rig, &two, true).unwrap_err(),
            CompareError::CannotAlign { common: 2 }
        );
        let mut renamed = rig.cameras().to_vec();
        for (i, c) in renamed.iter_mut().enumerate() {
            c.name = format!("other_{i}");
        }
        let none = compare(&rig, &Rig::new(renamed).unwrap(), false).unwrap_err();
        assert!(none.to_string().contains("cam_0") && none.to_string().contains("other_0"));
    }
}
