//! Forward kinematics: joint angles and a root placement -> world positions and frames of
//! every joint, for one subject's body proportions.

use crate::skeleton::Skeleton;
use crate::subject::Subject;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// World placement of every joint (skeleton order).
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Joint positions, world units.
    pub positions: Vec<Vector3<f64>>,
    /// Joint frames (local -> world rotation); a child's offset is expressed in its parent's frame.
    pub rotations: Vec<Matrix3<f64>>,
}

/// Local joint rotation from (roll about x, pitch about y, yaw about z) in degrees: Rz Ry Rx.
pub fn euler_deg(angles: [f64; 3]) -> Matrix3<f64> {
    let [x, y, z] = angles.map(f64::to_radians);
    Rotation3::from_euler_angles(x, y, z).into_inner()
}

/// Forward kinematics with the root at `root` (world) turned by `heading` (radians about z).
/// `angles` holds one (x, y, z) rotation per joint in degrees.
pub fn forward_kinematics(
    skeleton: &Skeleton,
    subject: &Subject,
    root: Vector3<f64>,
    heading: f64,
    angles: &[[f64; 3]],
) -> Pose {
    let n = skeleton.len();
    let mut positions = Vec::with_capacity(n);
    let mut rotations: Vec<Matrix3<f64>> = Vec::with_capacity(n);
    let heading_rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), heading).into_inner();
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let local = euler_deg(angles[j]);
        let offset = Vector3::from(joint.offset) * subject.length_scale[j];
        match skeleton.parents[j] {
            None => {
                positions.push(root + heading_rotation * offset);
                rotations.push(heading_rotation * local);
            }
            Some(p) => {
                positions.push(positions[p] + rotations[p] * offset);
                rotations.push(rotations[p] * local);
            }
        }
    }
    Pose {
        positions,
        rotations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_order_is_z_then_y_then_x() {
        let r = euler_deg([90.0, 0.0, 0.0]);
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
        let r = euler_deg([0.0, 90.0, 0.0]);
        assert!(
            (r * Vector3::x() + Vector3::z()).norm() < 1e-12,
            "positive pitch turns x down"
        );
        let r = euler_deg([0.0, 90.0, 90.0]);
        // Rz(90) Ry(90) x = Rz(90) (-z) = -z.
        assert!((r * Vector3::x() + Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn rest_pose_bone_lengths_equal_scaled_offsets() {
        let skeleton = Skeleton::builtin_or_file("rodent").unwrap();
        let subject = Subject::reference(&skeleton);
        let angles = vec![[0.0; 3]; skeleton.len()];
        let pose = forward_kinematics(
            &skeleton,
            &subject,
            Vector3::new(10.0, 20.0, 0.0),
            1.0,
            &angles,
        );
        for (j, parent) in skeleton.parents.iter().enumerate() {
            if let Some(p) = parent {
                let length = (pose.positions[j] - pose.positions[*p]).norm();
                let expected = Vector3::from(skeleton.joints[j].offset).norm();
                assert!((length - expected).abs() < 1e-9);
            }
        }
        let snout = skeleton
            .joint_names()
            .iter()
            .position(|n| n == "snout")
            .unwrap();
        let forward = pose.positions[snout] - pose.positions[0];
        assert!(
            (forward.y.atan2(forward.x) - 1.0).abs() < 0.1,
            "heading turns the body"
        );
    }
}
