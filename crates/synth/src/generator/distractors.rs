//! Distractors of the synthetic benchmark, foreground that is not the subject: bedding patches
//! on the arena floor that the subject's paws push about, and an experimenter's gloved hand
//! that reaches into the arena now and then. Drawn once per session from its own random
//! stream, then placed in every frame.

use crate::arena::Arena;
use crate::motion::Motion;
use crate::realism::Distractors;
use crate::render::body::Primitive;
use crate::render::primitives::{Shape, V3};
use crate::skeleton::{Skeleton, Texture};
use crate::subject::Subject;
use data::rng::Rng;
use nalgebra::{Matrix3, Vector3};

/// Bedding colour (wood shavings), before each patch's variation.
const BEDDING: [f32; 3] = [0.78, 0.69, 0.53];
/// Nitrile glove blue.
const GLOVE: [f32; 3] = [0.27, 0.43, 0.78];
/// Sleeve of a lab coat.
const SLEEVE: [f32; 3] = [0.86, 0.87, 0.9];

/// One bedding patch: its shape and where it lies in each frame.
#[derive(Clone, Debug)]
struct Patch {
    /// Semi-axes along and across the patch and its height, world units.
    radii: V3,
    /// Rotation about the vertical, radians.
    angle: f32,
    colour: [f32; 3],
    /// Centre on the floor per frame, `[frames]`.
    track: Vec<[f64; 2]>,
}

/// One visit of the hand: from above a wall down to a point near the floor and back.
#[derive(Clone, Debug)]
struct HandVisit {
    start: usize,
    frames: usize,
    /// Where the wrist enters the views: above the wall nearest the target.
    entry: V3,
    /// The lowest point of the wrist.
    target: V3,
}

/// The distractors of one session.
#[derive(Clone, Debug, Default)]
pub struct Distractions {
    patches: Vec<Patch>,
    visits: Vec<HandVisit>,
    /// World units per millimetre.
    mm: f32,
}

impl Distractions {
    /// Draws the patches and hand visits of a session whose subject moves as `motion`.
    pub fn draw(
        settings: &Distractors,
        skeleton: &Skeleton,
        subject: &Subject,
        arena: &Arena,
        motion: &Motion,
        fps: f64,
        rng: &mut Rng,
    ) -> Distractions {
        let mm = (0.001 / skeleton.units.in_metres()) as f32;
        let frames = motion.poses.len();
        let half = arena.half();
        let paws: Vec<(usize, f64)> = (0..skeleton.len())
            .filter(|&j| skeleton.joints[j].contact)
            .map(|j| (j, subject.part_radius(skeleton, j)))
            .collect();
        let patches = (0..settings.bedding)
            .map(|_| {
                let radii = V3::new(
                    rng.range(10.0, 22.0) as f32,
                    rng.range(6.0, 14.0) as f32,
                    2.5,
                ) * mm;
                let start = [rng.range(-0.92, 0.92) * half, rng.range(-0.92, 0.92) * half];
                let tone = rng.range(0.85, 1.1) as f32;
                Patch {
                    radii,
                    angle: rng.range(0.0, std::f64::consts::PI) as f32,
                    colour: BEDDING.map(|c| (c * tone).min(1.0)),
                    track: pushed_track(start, radii.x as f64, &paws, motion, 0.95 * half),
                }
            })
            .collect();
        let duration_minutes = frames as f64 / fps / 60.0;
        let expected = settings.hands_per_minute * duration_minutes;
        let count = (expected + rng.uniform()).floor() as usize;
        let mut visits: Vec<HandVisit> = (0..count)
            .filter_map(|_| hand_visit(arena, motion, fps, mm, rng))
            .collect();
        visits.sort_by_key(|v| v.start);
        Distractions {
            patches,
            visits,
            mm,
        }
    }

    /// The distractors' solids in frame `t`.
    pub fn primitives(&self, t: usize) -> Vec<Primitive> {
        let mut parts: Vec<Primitive> = self
            .patches
            .iter()
            .map(|patch| {
                let [x, y] = patch.track[t.min(patch.track.len() - 1)];
                let (s, c) = patch.angle.sin_cos();
                let axes = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
                let centre = V3::new(x as f32, y as f32, 0.6 * patch.radii.z);
                solid(
                    Shape::ellipsoid(centre, &axes, patch.radii),
                    patch.colour,
                    Texture::Fur,
                    patch.radii.x,
                )
            })
            .collect();
        for visit in &self.visits {
            if let Some(wrist) = visit.wrist(t) {
                parts.extend(self.hand(visit, wrist));
            }
        }
        parts
    }

    /// How far a hand reaches into the arena in frame `t`, in [0, 1] (0 when none is there).
    pub fn hand_presence(&self, t: usize) -> f64 {
        self.visits
            .iter()
            .map(|v| v.reach(t).unwrap_or(0.0))
            .fold(0.0, f64::max)
    }

    /// Where each bedding patch lies in frame `t` (its centre on the floor).
    pub fn bedding(&self, t: usize) -> Vec<[f64; 2]> {
        self.patches
            .iter()
            .map(|p| p.track[t.min(p.track.len() - 1)])
            .collect()
    }

    /// Frames in which a hand is in the arena.
    pub fn hand_frames(&self) -> usize {
        self.visits.iter().map(|v| v.frames).sum()
    }

    /// The arm (a sleeve) from far outside the arena to the wrist, and the gloved hand.
    fn hand(&self, visit: &HandVisit, wrist: V3) -> [Primitive; 3] {
        let mm = self.mm;
        let outward = (visit.entry - visit.target).normalize();
        let shoulder = wrist + outward * 700.0 * mm;
        let along = -outward;
        let side = along.cross(&V3::z()).try_normalize(1e-6).unwrap_or(V3::x());
        let palm = along.cross(&side);
        let axes = Matrix3::from_columns(&[along, side, palm]);
        let centre = wrist + along * 55.0 * mm;
        [
            solid(
                Shape::Capsule {
                    a: shoulder,
                    b: wrist - along * 40.0 * mm,
                    radius: 42.0 * mm,
                },
                SLEEVE,
                Texture::Fur,
                42.0 * mm,
            ),
            solid(
                Shape::Capsule {
                    a: wrist - along * 45.0 * mm,
                    b: wrist,
                    radius: 30.0 * mm,
                },
                GLOVE,
                Texture::Plain,
                30.0 * mm,
            ),
            solid(
                Shape::ellipsoid(centre, &axes, V3::new(75.0, 45.0, 18.0) * mm),
                GLOVE,
                Texture::Plain,
                45.0 * mm,
            ),
        ]
    }
}

impl HandVisit {
    /// How far the hand has come, [0, 1], in frame `t` of the visit (`None` outside it): in
    /// for the first third, still, then out for the last third.
    fn reach(&self, t: usize) -> Option<f64> {
        if t < self.start || t >= self.start + self.frames {
            return None;
        }
        let p = (t - self.start) as f64 / (self.frames - 1).max(1) as f64;
        let ease = |x: f64| x * x * (3.0 - 2.0 * x);
        Some(if p < 1.0 / 3.0 {
            ease(3.0 * p)
        } else if p > 2.0 / 3.0 {
            ease(3.0 * (1.0 - p))
        } else {
            1.0
        })
    }

    fn wrist(&self, t: usize) -> Option<V3> {
        let r = self.reach(t)? as f32;
        Some(self.entry + (self.target - self.entry) * r)
    }
}

/// A visit of 1-2.5 s at a random time, reaching a point on the floor away from the subject.
fn hand_visit(
    arena: &Arena,
    motion: &Motion,
    fps: f64,
    mm: f32,
    rng: &mut Rng,
) -> Option<HandVisit> {
    let total = motion.poses.len();
    let frames = ((rng.range(1.0, 2.5) * fps).round() as usize).clamp(3, total);
    let start = rng.below(total - frames + 1);
    let subject = motion.poses[start + frames / 2].positions[0];
    let half = arena.half();
    let mut best = None;
    let mut farthest = -1.0;
    for _ in 0..20 {
        let point = [rng.range(-0.8, 0.8) * half, rng.range(-0.8, 0.8) * half];
        let distance = ((point[0] - subject.x).powi(2) + (point[1] - subject.y).powi(2)).sqrt();
        if distance > farthest {
            farthest = distance;
            best = Some(point);
        }
        if distance > 0.35 * arena.side {
            break;
        }
    }
    let [x, y] = best?;
    let target = V3::new(x as f32, y as f32, 60.0 * mm);
    // Enter over the nearest wall, above its top.
    let (axis, sign) = if x.abs() > y.abs() {
        (0, x.signum())
    } else {
        (1, y.signum())
    };
    let mut entry = target;
    entry[axis] = (1.1 * sign * half) as f32;
    entry.z = arena.wall_height as f32 + 250.0 * mm;
    Some(HandVisit {
        start,
        frames,
        entry,
        target,
    })
}

/// A patch's centre over the frames: it stays put unless a paw on the floor passes over it,
/// which pushes it along with the paw.
fn pushed_track(
    start: [f64; 2],
    radius: f64,
    paws: &[(usize, f64)],
    motion: &Motion,
    limit: f64,
) -> Vec<[f64; 2]> {
    let mut centre = start;
    let mut track = Vec::with_capacity(motion.poses.len());
    for (t, pose) in motion.poses.iter().enumerate() {
        if t > 0 {
            for &(j, paw_radius) in paws {
                let now: Vector3<f64> = pose.positions[j];
                let before = motion.poses[t - 1].positions[j];
                let touching = now.z < 2.5 * paw_radius
                    && ((now.x - centre[0]).powi(2) + (now.y - centre[1]).powi(2)).sqrt()
                        < radius + paw_radius;
                if touching {
                    centre = [
                        (centre[0] + 0.8 * (now.x - before.x)).clamp(-limit, limit),
                        (centre[1] + 0.8 * (now.y - before.y)).clamp(-limit, limit),
                    ];
                }
            }
        }
        track.push(centre);
    }
    track
}

/// A solid that is not the subject, with its texture in its own frame.
fn solid(shape: Shape, colour: [f32; 3], texture: Texture, size: f32) -> Primitive {
    let (lo, _) = shape.bounds();
    Primitive {
        shape,
        colour,
        texture,
        tex_origin: lo,
        tex_frame: Matrix3::identity(),
        tex_scale: 1.0 / (0.45 * size),
    }
}
