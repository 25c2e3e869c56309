//! The agent's body as render primitives: one solid per joint's body part, placed by a pose,
//! sized and coloured by the subject, with a texture frame that moves with the bone.

use super::primitives::{Shape, V3};
use crate::kinematics::Pose;
use crate::skeleton::{Part, Skeleton, Texture};
use crate::subject::Subject;
use nalgebra::{Matrix3, Vector3};

/// One body part ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The solid, in world coordinates.
    pub shape: Shape,
    /// Albedo, 0-1 per channel.
    pub colour: [f32; 3],
    /// Surface pattern.
    pub texture: Texture,
    /// World -> texture coordinates: `tex_frame * (p - tex_origin) * tex_scale`.
    pub tex_origin: V3,
    /// Rotation world -> the part's own frame (the pattern moves with the body).
    pub tex_frame: Matrix3<f32>,
    /// Texture coordinates per world unit.
    pub tex_scale: f32,
}

/// The body parts of `pose` (joints without a part or with a zero-length bone are skipped).
pub fn build_body(skeleton: &Skeleton, subject: &Subject, pose: &Pose) -> Vec<Primitive> {
    let f = |v: &Vector3<f64>| V3::new(v.x as f32, v.y as f32, v.z as f32);
    let mut parts = Vec::with_capacity(skeleton.len());
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let scale = subject.radius_scale[j] as f32;
        let end = f(&pose.positions[j]);
        let parent = skeleton.parents[j];
        let start = parent.map_or(end, |p| f(&pose.positions[p]));
        let frame = pose.rotations[parent.unwrap_or(j)].cast::<f32>();
        let bone = end - start;
        let (shape, size) = match &joint.part {
            Part::None => continue,
            Part::Sphere { radius } => {
                let radius = *radius as f32 * scale;
                (
                    Shape::Sphere {
                        centre: end,
                        radius,
                    },
                    radius,
                )
            }
            Part::Capsule { radius } => {
                let radius = *radius as f32 * scale;
                if bone.norm() < 1e-3 * radius {
                    (
                        Shape::Sphere {
                            centre: end,
                            radius,
                        },
                        radius,
                    )
                } else {
                    (
                        Shape::Capsule {
                            a: start,
                            b: end,
                            radius,
                        },
                        radius,
                    )
                }
            }
            Part::Ellipsoid { radii } => {
                let (side, up) = (radii[0] as f32 * scale, radii[1] as f32 * scale);
                let Some(shape) = ellipsoid_around_bone(start, end, &frame, side, up) else {
                    continue;
                };
                (shape, side.min(up))
            }
        };
        let c = subject.colours[j];
        parts.push(Primitive {
            shape,
            colour: [c[0], c[1], c[2]].map(|v| v as f32 / 255.0),
            texture: joint.texture,
            tex_origin: start,
            tex_frame: frame.transpose(),
            tex_scale: 1.0 / (0.45 * size),
        });
    }
    parts
}

/// An ellipsoid centred on the bone's midpoint with one axis along the bone (reaching past both
/// joints by a third of its thickness) and the others sideways / upwards in the parent frame.
fn ellipsoid_around_bone(
    start: V3,
    end: V3,
    frame: &Matrix3<f32>,
    side: f32,
    up: f32,
) -> Option<Shape> {
    let bone = end - start;
    let length = bone.norm();
    if length < 1e-6 {
        return None;
    }
    let along = bone / length;
    let lateral_guess = frame.column(1).into_owned();
    let mut lateral = lateral_guess - along * along.dot(&lateral_guess);
    if lateral.norm() < 1e-3 {
        let fallback = frame.column(2).into_owned();
        lateral = fallback - along * along.dot(&fallback);
    }
    let lateral = lateral.normalize();
    let upward = along.cross(&lateral);
    let radii = V3::new(length / 2.0 + 0.35 * side.min(up), side, up);
    let axes = Matrix3::from_columns(&[along, lateral, upward]);
    Some(Shape::ellipsoid((start + end) / 2.0, &axes, radii))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics;

    #[test]
    fn every_joint_lies_inside_some_body_part_of_the_rest_pose() {
        for preset in ["rodent", "human"] {
            let skeleton = Skeleton::builtin_or_file(preset).unwrap();
            let subject = Subject::reference(&skeleton);
            let angles = vec![[0.0; 3]; skeleton.len()];
            let pose = forward_kinematics(&skeleton, &subject, Vector3::zeros(), 0.3, &angles);
            let body = build_body(&skeleton, &subject, &pose);
            for (j, p) in pose.positions.iter().enumerate() {
                let p = p.cast::<f32>();
                // A ray from far above through the joint must hit a part before reaching it.
                let origin = p + V3::new(0.0, 0.0, 1e4);
                let down = V3::new(0.0, 0.0, -1.0);
                let hit = body
                    .iter()
                    .filter_map(|part| part.shape.intersect(&origin, &down))
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    hit <= 1e4 + 1e-2,
                    "{preset}: joint {} is outside the body",
                    skeleton.joints[j].name
                );
            }
        }
    }
}
