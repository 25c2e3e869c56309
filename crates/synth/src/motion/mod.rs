//! Behaviour-like motion for any skeleton: behaviour signals (see [`behaviour`]) mapped onto
//! each joint's channels, smooth joint-angle trajectories inside the joint limits, the root
//! kept on its path and the lowest feet on the floor.

pub mod behaviour;
mod travel;
mod waypoints;

use crate::arena::Arena;
use crate::kinematics::{forward_kinematics, Pose};
use crate::realism::MotionRealism;
use crate::skeleton::Skeleton;
use crate::subject::Subject;
use behaviour::Signals;
use data::rng::Rng;
use nalgebra::Vector3;
use std::f64::consts::TAU;

/// A generated session: per frame its signals, joint angles and world pose.
#[derive(Clone, Debug)]
pub struct Motion {
    /// `[frames]` behaviour signals.
    pub signals: Vec<Signals>,
    /// `[frames][joints]` of (x, y, z) joint angles in degrees, inside the limits.
    pub angles: Vec<Vec<[f64; 3]>>,
    /// `[frames]` world poses (every joint's position and orientation).
    pub poses: Vec<Pose>,
}

/// Generates `frames` frames at `fps` for `subject`, roaming the arena's roaming square, with
/// the behaviours `realism` asks for beyond the clean benchmark's.
pub fn generate(
    skeleton: &Skeleton,
    subject: &Subject,
    arena: &Arena,
    realism: &MotionRealism,
    frames: usize,
    fps: f64,
    rng: &mut Rng,
) -> Motion {
    let roam = arena.roam;
    let signals = behaviour::generate(&skeleton.motion, realism, roam, frames, fps, rng);
    let wander = Wander::draw(skeleton.len(), rng);
    let limit = 0.54 * roam;
    let rest_height = skeleton.joints[0].offset[2] * subject.length_scale[0];
    let softness = 0.03 * rest_height.abs().max(1.0);
    let floor = FloorContact::new(skeleton, subject, softness);
    let walls = Walls::new(
        skeleton,
        subject,
        arena.half() - 0.01 * arena.side,
        softness,
    );
    let mut angles = Vec::with_capacity(frames);
    let mut poses = Vec::with_capacity(frames);
    for (t, s) in signals.iter().enumerate() {
        let frame_angles = joint_angles(skeleton, s, &wander, t as f64 / fps);
        let root = Vector3::new(
            soft_clamp(s.position[0], -limit, limit, 0.1 * limit, 0.1 * limit),
            soft_clamp(s.position[1], -limit, limit, 0.1 * limit, 0.1 * limit),
            0.0,
        );
        let mut pose = forward_kinematics(skeleton, subject, root, s.heading, &frame_angles);
        let lift = -floor.lowest(&pose);
        let inward = walls.inward_shift(&pose);
        pose.positions
            .iter_mut()
            .for_each(|p| *p += Vector3::new(inward[0], inward[1], lift));
        angles.push(frame_angles);
        poses.push(pose);
    }
    Motion {
        signals,
        angles,
        poses,
    }
}

/// Joint angles (degrees) of one frame: the sum of the behaviour channels, soft-limited.
fn joint_angles(skeleton: &Skeleton, s: &Signals, wander: &Wander, time: f64) -> Vec<[f64; 3]> {
    skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let cycle = TAU * (s.phase + joint.gait_phase);
            let swing = s.speed * cycle.sin();
            let flex = s.speed * (0.5 - 0.5 * cycle.cos()).powi(2);
            let look = [s.look[0], s.look[1], s.look[0]];
            std::array::from_fn(|a| {
                let mut raw = joint.gait[a] * swing
                    + joint.gait_flex[a] * flex
                    + joint.rear[a] * s.rear
                    + joint.look[a] * look[a]
                    + joint.turn[a] * s.turn
                    + joint.wander[a] * wander.value(j, a, time) * s.liveliness;
                // The newer channels, only where their signals are on (the clean benchmark
                // keeps its exact sums).
                if s.groom != 0.0 {
                    raw += joint.groom[a] * s.groom;
                }
                if s.bend != 0.0 {
                    raw += joint.bend[a] * s.bend;
                }
                if s.scratch != 0.0 {
                    raw += joint.scratch[a] * scratching(joint.offset[1], s.scratch);
                }
                let [lo, hi] = joint.limits[a];
                let width = 0.2 * (hi - lo);
                soft_clamp(
                    raw,
                    lo,
                    hi,
                    width.min(-0.5 * lo).max(0.05 * (hi - lo)),
                    width.min(0.5 * hi).max(0.05 * (hi - lo)),
                )
            })
        })
        .collect()
}

/// How much of its scratching channel a joint takes: a limb joint (offset to one side) only
/// when its side scratches (`scratch` > 0 is the left), a joint on the midline towards the
/// scratching side (signed).
fn scratching(lateral_offset: f64, scratch: f64) -> f64 {
    if lateral_offset > 0.0 {
        scratch.max(0.0)
    } else if lateral_offset < 0.0 {
        (-scratch).max(0.0)
    } else {
        scratch
    }
}

/// Identity inside [lo + w_lo, hi - w_hi], easing into (lo, hi) with tanh outside (C2).
pub fn soft_clamp(x: f64, lo: f64, hi: f64, w_lo: f64, w_hi: f64) -> f64 {
    if x > hi - w_hi {
        hi - w_hi + w_hi * ((x - hi + w_hi) / w_hi).tanh()
    } else if x < lo + w_lo {
        lo + w_lo - w_lo * ((lo + w_lo - x) / w_lo).tanh()
    } else {
        x
    }
}

/// Slow random movement: per joint and axis a sum of three sinusoids (0.05-0.6 Hz), in [-1, 1].
struct Wander {
    /// `[joints * 3][3]` of (amplitude, frequency Hz, phase).
    terms: Vec<[[f64; 3]; 3]>,
}

impl Wander {
    fn draw(joints: usize, rng: &mut Rng) -> Wander {
        let terms = (0..joints * 3)
            .map(|_| {
                let raw: [[f64; 3]; 3] = std::array::from_fn(|_| {
                    [
                        rng.range(0.3, 1.0),
                        rng.range(0.05, 0.6),
                        rng.range(0.0, TAU),
                    ]
                });
                let total: f64 = raw.iter().map(|t| t[0]).sum();
                raw.map(|[a, f, p]| [a / total, f, p])
            })
            .collect();
        Wander { terms }
    }

    fn value(&self, joint: usize, axis: usize, time: f64) -> f64 {
        self.terms[joint * 3 + axis]
            .iter()
            .map(|[a, f, p]| a * (TAU * f * time + p).sin())
            .sum()
    }
}

/// The body's lowest point: a soft minimum over the contact joints (or, for skeletons without
/// any, over all body parts) of height minus part thickness.
struct FloorContact {
    joints: Vec<(usize, f64)>,
    softness: f64,
}

impl FloorContact {
    fn new(skeleton: &Skeleton, subject: &Subject, softness: f64) -> FloorContact {
        let contacts: Vec<usize> = (0..skeleton.len())
            .filter(|&j| skeleton.joints[j].contact)
            .collect();
        let chosen = if contacts.is_empty() {
            (0..skeleton.len()).collect()
        } else {
            contacts
        };
        FloorContact {
            joints: chosen
                .into_iter()
                .map(|j| (j, subject.part_radius(skeleton, j)))
                .collect(),
            softness,
        }
    }

    fn lowest(&self, pose: &Pose) -> f64 {
        let heights: Vec<f64> = self
            .joints
            .iter()
            .map(|&(j, r)| pose.positions[j].z - r)
            .collect();
        let min = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let sum: f64 = heights
            .iter()
            .map(|h| (-(h - min) / self.softness).exp())
            .sum();
        min - self.softness * sum.ln()
    }
}

/// Keeps the whole body inside the walls: the smallest smooth sideways shift that brings the
/// soft extremes of all body parts within `limit` of the centre on both axes.
struct Walls {
    radii: Vec<f64>,
    limit: f64,
    softness: f64,
}

impl Walls {
    fn new(skeleton: &Skeleton, subject: &Subject, limit: f64, softness: f64) -> Walls {
        Walls {
            radii: (0..skeleton.len())
                .map(|j| subject.part_radius(skeleton, j))
                .collect(),
            limit,
            softness,
        }
    }

    fn inward_shift(&self, pose: &Pose) -> [f64; 2] {
        let tau = self.softness;
        let soft_max = |values: &mut dyn Iterator<Item = f64>| {
            let values: Vec<f64> = values.collect();
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            max + tau
                * values
                    .iter()
                    .map(|v| ((v - max) / tau).exp())
                    .sum::<f64>()
                    .ln()
        };
        let soft_relu = |u: f64| {
            if u > 30.0 * tau {
                u
            } else {
                tau * (u / tau).exp().ln_1p()
            }
        };
        std::array::from_fn(|axis| {
            let high = soft_max(
                &mut pose
                    .positions
                    .iter()
                    .zip(&self.radii)
                    .map(|(p, r)| p[axis] + r),
            );
            let low = -soft_max(
                &mut pose
                    .positions
                    .iter()
                    .zip(&self.radii)
                    .map(|(p, r)| -p[axis] + r),
            );
            soft_relu(-self.limit - low) - soft_relu(high - self.limit)
        })
    }
}
