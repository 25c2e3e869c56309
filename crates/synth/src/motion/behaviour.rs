//! The behaviour layer: a sequence of behaviours (walk, pause, rear, explore and, with
//! [`MotionRealism`], turning on the spot, resting and grooming) driving smooth signals: root
//! path through waypoints covering the arena, speed and direction of travel (forwards,
//! backwards or sideways), gait phase, rearing, gaze, grooming and lateral bends.

use super::travel::{Leg, TravelModes};
use super::waypoints::WaypointTour;
use crate::realism::MotionRealism;
use crate::skeleton::MotionParams;
use data::rng::Rng;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// What the agent is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Behaviour {
    /// Walking with a gait towards the next waypoint.
    Walk,
    /// Standing still.
    Pause,
    /// Rearing (rodent) or reaching (human).
    Rear,
    /// Exploring with the head down, looking around.
    Explore,
    /// Turning on the spot.
    Pivot,
    /// Several seconds nearly still.
    Rest,
    /// Seated grooming: head and forelimbs busy, body still.
    Groom,
}

/// The signals of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Root position on the floor (before the roaming clamp), world units.
    pub position: [f64; 2],
    /// Heading, radians (0 = +x).
    pub heading: f64,
    /// Heading rate over the largest turn rate, about [-1, 1].
    pub turn: f64,
    /// Speed over the top walking speed, [0, 1].
    pub speed: f64,
    /// Gait phase, cycles.
    pub phase: f64,
    /// Rearing / reaching, [0, 1].
    pub rear: f64,
    /// Gaze yaw and pitch, about [-1, 1].
    pub look: [f64; 2],
    /// The behaviour of this frame.
    pub behaviour: Behaviour,
    /// Direction of travel relative to the heading, radians (0 forwards, +-pi backwards,
    /// +-pi/2 sideways).
    pub travel: f64,
    /// Grooming, [0, 1].
    pub groom: f64,
    /// Scratching with a hind limb, about [-1, 1]: positive the left limb, negative the right.
    pub scratch: f64,
    /// Lateral bend of the body, about [-1, 1] (positive bends to the left).
    pub bend: f64,
    /// Scale of the slow random movement of the joints: 1 in the clean benchmark, small at
    /// rest, larger with pose variation.
    pub liveliness: f64,
}

/// A critically damped second-order follower: C1 output, bounded acceleration.
#[derive(Clone, Copy, Debug)]
struct Follower {
    value: f64,
    velocity: f64,
    omega: f64,
}

impl Follower {
    fn new(value: f64, omega: f64) -> Follower {
        Follower {
            value,
            velocity: 0.0,
            omega,
        }
    }

    fn step(&mut self, target: f64, dt: f64) -> f64 {
        let acceleration =
            self.omega * self.omega * (target - self.value) - 2.0 * self.omega * self.velocity;
        self.velocity += acceleration * dt;
        self.value += self.velocity * dt;
        self.value
    }
}

/// Generates `frames` frames of behaviour signals at `fps` in a roaming square of side `roam`
/// centred on the origin. With every `realism` setting at zero these are the clean
/// benchmark's signals, draw for draw; the newer behaviours draw from a stream of their own.
pub fn generate(
    params: &MotionParams,
    realism: &MotionRealism,
    roam: f64,
    frames: usize,
    fps: f64,
    rng: &mut Rng,
) -> Vec<Signals> {
    let dt = 1.0 / fps;
    let mut extra = rng.fork(0xBE4A_0001);
    let travel_modes = TravelModes::new(realism);
    // The legs of the current walking bout still to come, last first.
    let mut legs: Vec<Leg> = Vec::new();
    let mut waypoints = WaypointTour::new(params.waypoint_grid, roam);
    let start = waypoints.random_point_in_cell(rng.below(waypoints.cells()), rng);
    let mut position = start;
    let mut heading = rng.range(-PI, PI);
    let mut target = waypoints.next(position, rng);
    let (mut speed, mut rear) = (Follower::new(0.0, 3.0), Follower::new(0.0, 2.5));
    let mut turn = Follower::new(0.0, 6.0);
    let mut look = [Follower::new(0.0, 4.0), Follower::new(0.0, 4.0)];
    let mut travel = Follower::new(0.0, 5.0);
    let mut travel_target = 0.0;
    let mut groom = Follower::new(0.0, 3.0);
    let mut scratch = Follower::new(0.0, 3.0);
    let mut bend = Follower::new(0.0, 3.5);
    let (mut bend_target, mut bend_timer, mut bend_side) = (0.0, 0.0, 1.0);
    let wander_gain = 1.0 + 1.5 * realism.pose;
    // With pose variation the head turns further to the sides.
    let look_gain = 1.0 + 0.5 * realism.pose;
    let mut wander = Follower::new(wander_gain, 1.5);
    let mut pivot_direction = 1.0;
    let mut phase = rng.uniform();
    let mut behaviour = Behaviour::Walk;
    let mut remaining = rng.range(1.5, 4.0);
    let mut targets = behaviour_targets(behaviour, realism, rng);
    let mut gaze_timer = 0.0;
    let mut out = Vec::with_capacity(frames);
    for t in 0..frames {
        remaining -= dt;
        if remaining <= 0.0 {
            if let Some(leg) = legs.pop() {
                // The next leg of a walking bout.
                travel_target = leg.mode.angle(travel.value, &mut extra);
                remaining = leg.duration;
                targets.speed = leg.speed;
            } else {
                behaviour = next_behaviour(params, realism, behaviour, rng);
                remaining = match behaviour {
                    Behaviour::Walk => rng.range(1.5, 5.0),
                    Behaviour::Pause => rng.range(1.0, 3.0),
                    Behaviour::Rear => rng.range(1.5, 3.0),
                    Behaviour::Explore => rng.range(1.0, 3.0),
                    Behaviour::Pivot => extra.range(0.5, 1.4),
                    Behaviour::Rest => extra.range(3.0, 8.0),
                    Behaviour::Groom => extra.range(2.0, 6.0),
                };
                targets = behaviour_targets(behaviour, realism, rng);
                if behaviour == Behaviour::Walk && !travel_modes.forward_only() {
                    legs = travel_modes.plan(remaining, targets.speed, &mut extra);
                    let first = legs.pop().expect("a walk has its forward leg");
                    travel_target = first.mode.angle(travel.value, &mut extra);
                    remaining = first.duration;
                    targets.speed = first.speed;
                }
                if behaviour == Behaviour::Pivot {
                    pivot_direction = if extra.uniform() < 0.5 { 1.0 } else { -1.0 };
                }
                if behaviour == Behaviour::Groom && extra.uniform() < 0.4 {
                    // Scratching, seated, with one hind limb instead of washing the face.
                    targets.scratch = if extra.uniform() < 0.5 { 1.0 } else { -1.0 };
                    targets.groom = 0.35;
                }
            }
        }
        gaze_timer -= dt;
        if gaze_timer <= 0.0 {
            gaze_timer = rng.range(0.4, 1.2);
            let spread = if behaviour == Behaviour::Walk {
                0.3
            } else {
                1.0
            };
            targets.look = [
                rng.range(-spread, spread) * look_gain,
                targets.look_pitch + rng.range(-0.3, 0.3),
            ];
        }
        if realism.pose > 0.0 {
            bend_timer -= dt;
            if bend_timer <= 0.0 {
                bend_timer = extra.range(1.0, 3.0);
                // Bends are mostly clear ones, held for a while, now and then to the other side;
                // walking keeps the body straighter.
                if extra.uniform() < 0.4 {
                    bend_side = -bend_side;
                }
                let reach = match behaviour {
                    Behaviour::Walk | Behaviour::Pivot => 0.8,
                    _ => 1.0,
                };
                bend_target = bend_side * extra.range(0.7, 1.0) * reach * realism.pose.min(1.5);
            }
        }
        let distance =
            ((target[0] - position[0]).powi(2) + (target[1] - position[1]).powi(2)).sqrt();
        let desired = (target[1] - position[1]).atan2(target[0] - position[0]) - travel.value;
        let mut error = wrap_angle(desired - heading);
        // Reached, or passed close by (it is behind): on to the next waypoint, no circling.
        let passed = error.abs() > 1.75 && distance < 0.25 * roam / params.waypoint_grid as f64;
        if distance < 0.05 * roam || passed {
            target = waypoints.next(position, rng);
            error = wrap_angle(
                (target[1] - position[1]).atan2(target[0] - position[0]) - travel.value - heading,
            );
        }
        let moving = 0.25 + 0.75 * speed.value.clamp(0.0, 1.0);
        let wanted_turn = if behaviour == Behaviour::Pivot {
            pivot_direction
        } else {
            (4.0 * error / params.turn_rate.to_radians()).clamp(-1.0, 1.0) * moving
        };
        let turn_now = turn.step(wanted_turn, dt);
        heading += turn_now * params.turn_rate.to_radians() * dt;
        // Slow down in sharp turns, and more so near the waypoint, so that the path bends
        // towards it instead of circling it.
        let turn_radius = params.walk_speed / params.turn_rate.to_radians();
        let near = (distance / (3.0 * turn_radius)).min(1.0);
        let sharpness = (error.abs() / FRAC_PI_2).min(1.0);
        let speed_target = targets.speed * (1.0 - 0.85 * sharpness * (1.0 - 0.5 * near));
        let speed_now = speed.step(speed_target, dt).max(0.0);
        let step = speed_now * params.walk_speed * dt;
        let travel_now = travel.step(travel_target, dt);
        let direction = heading + travel_now;
        position = [
            position[0] + step * direction.cos(),
            position[1] + step * direction.sin(),
        ];
        // The legs step forwards, backwards when backing away, and in place (at half the
        // rate) when sidestepping, changing smoothly with the direction of travel.
        let stepping = travel_now.cos() + 0.5 * travel_now.sin().abs();
        phase += step / params.stride * stepping;
        if behaviour == Behaviour::Pivot {
            // Stepping in place while turning.
            phase += 1.5 * turn_now.abs() * dt;
        }
        let groom_now = groom.step(targets.groom, dt);
        let mut look_yaw = targets.look[0];
        if groom_now > 0.0 {
            // Grooming strokes: the head sweeps at about 3.5 Hz.
            look_yaw += 0.6 * groom_now * (TAU * 3.5 * t as f64 * dt).sin();
        }
        out.push(Signals {
            position,
            heading,
            turn: turn_now,
            speed: speed_now,
            phase,
            rear: rear.step(targets.rear, dt).clamp(0.0, 1.0),
            look: [
                look[0].step(look_yaw, dt),
                look[1].step(targets.look[1], dt),
            ],
            behaviour,
            travel: travel_now,
            groom: groom_now,
            scratch: scratch.step(targets.scratch, dt),
            bend: bend.step(bend_target, dt),
            liveliness: wander.step(wander_gain * targets.liveliness, dt),
        });
    }
    out
}

/// Wraps an angle to (-pi, pi].
fn wrap_angle(a: f64) -> f64 {
    let wrapped = (a + PI).rem_euclid(TAU) - PI;
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

struct Targets {
    speed: f64,
    rear: f64,
    look: [f64; 2],
    look_pitch: f64,
    groom: f64,
    scratch: f64,
    liveliness: f64,
}

fn behaviour_targets(behaviour: Behaviour, realism: &MotionRealism, rng: &mut Rng) -> Targets {
    // With pose variation, rears reach from a crouch's height to a full stretch.
    let lowest_rear = 0.75 - 0.4 * realism.pose.min(1.0);
    let (speed, rear, look_pitch) = match behaviour {
        Behaviour::Walk => (rng.range(0.7, 1.0), 0.0, 0.1),
        Behaviour::Pause => (0.0, 0.0, rng.range(-0.3, 0.3)),
        Behaviour::Rear => (0.0, rng.range(lowest_rear, 1.0), -0.7),
        Behaviour::Explore => (rng.range(0.15, 0.3), 0.0, 0.7),
        Behaviour::Pivot => (0.0, 0.0, 0.0),
        Behaviour::Rest => (0.0, 0.0, 0.5),
        Behaviour::Groom => (0.0, 0.2, 0.6),
    };
    Targets {
        speed,
        rear,
        look: [0.0, look_pitch],
        look_pitch,
        // A resting animal hunches: half the grooming curl, forelimbs down.
        groom: match behaviour {
            Behaviour::Groom => 1.0,
            Behaviour::Rest => 0.5,
            _ => 0.0,
        },
        scratch: 0.0,
        liveliness: if behaviour == Behaviour::Rest {
            0.15
        } else {
            1.0
        },
    }
}

fn next_behaviour(
    params: &MotionParams,
    realism: &MotionRealism,
    current: Behaviour,
    rng: &mut Rng,
) -> Behaviour {
    // After any other behaviour the agent mostly walks again; no behaviour but walking repeats.
    let walk = if current == Behaviour::Walk {
        params.walk * 0.3
    } else {
        params.walk * 2.0
    };
    let weight = |b: Behaviour, w: f64| if b == current { 0.0 } else { w };
    let choices = [
        (Behaviour::Walk, walk),
        (Behaviour::Pause, weight(Behaviour::Pause, params.pause)),
        (
            Behaviour::Rear,
            weight(Behaviour::Rear, params.rear * (1.0 + 3.0 * realism.pose)),
        ),
        (
            Behaviour::Explore,
            weight(Behaviour::Explore, params.explore),
        ),
        (Behaviour::Pivot, weight(Behaviour::Pivot, realism.pivot)),
        (Behaviour::Rest, weight(Behaviour::Rest, realism.rest)),
        (Behaviour::Groom, weight(Behaviour::Groom, realism.groom)),
    ];
    let total: f64 = choices.iter().map(|c| c.1).sum();
    let mut pick = rng.uniform() * total;
    for (choice, weight) in choices {
        if pick < weight {
            return choice;
        }
        pick -= weight;
    }
    Behaviour::Walk
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-TAU - 0.5) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn follower_reaches_its_target_without_overshoot() {
        let mut f = Follower::new(0.0, 4.0);
        let values: Vec<f64> = (0..300).map(|_| f.step(1.0, 1.0 / 30.0)).collect();
        assert!(values.iter().all(|&v| v <= 1.0 + 1e-3));
        assert!((values[299] - 1.0).abs() < 1e-3);
    }
}
