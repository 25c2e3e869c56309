//! The behaviour layer: a sequence of behaviours (walk, pause, rear, explore) driving smooth
//! signals: root path through waypoints covering the arena, speed, gait phase, rearing, gaze.

use crate::skeleton::MotionParams;
use data::rng::Rng;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// What the agent is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Behaviour {
    /// Walking with a gait towards the next waypoint.
    Walk,
    /// Standing still.
    Pause,
    /// Rearing (rodent) or reaching (human).
    Rear,
    /// Exploring with the head down, looking around.
    Explore,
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
/// centred on the origin.
pub fn generate(
    params: &MotionParams,
    roam: f64,
    frames: usize,
    fps: f64,
    rng: &mut Rng,
) -> Vec<Signals> {
    let dt = 1.0 / fps;
    let mut waypoints = WaypointTour::new(params.waypoint_grid, roam);
    let start = waypoints.random_point_in_cell(rng.below(waypoints.cells()), rng);
    let mut position = start;
    let mut heading = rng.range(-PI, PI);
    let mut target = waypoints.next(position, rng);
    let (mut speed, mut rear) = (Follower::new(0.0, 3.0), Follower::new(0.0, 2.5));
    let mut turn = Follower::new(0.0, 6.0);
    let mut look = [Follower::new(0.0, 4.0), Follower::new(0.0, 4.0)];
    let mut phase = rng.uniform();
    let mut behaviour = Behaviour::Walk;
    let mut remaining = rng.range(1.5, 4.0);
    let mut targets = behaviour_targets(behaviour, rng);
    let mut gaze_timer = 0.0;
    let mut out = Vec::with_capacity(frames);
    for _ in 0..frames {
        remaining -= dt;
        if remaining <= 0.0 {
            behaviour = next_behaviour(params, behaviour, rng);
            remaining = match behaviour {
                Behaviour::Walk => rng.range(1.5, 5.0),
                Behaviour::Pause => rng.range(1.0, 3.0),
                Behaviour::Rear => rng.range(1.5, 3.0),
                Behaviour::Explore => rng.range(1.0, 3.0),
            };
            targets = behaviour_targets(behaviour, rng);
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
                rng.range(-spread, spread),
                targets.look_pitch + rng.range(-0.3, 0.3),
            ];
        }
        let distance =
            ((target[0] - position[0]).powi(2) + (target[1] - position[1]).powi(2)).sqrt();
        let desired = (target[1] - position[1]).atan2(target[0] - position[0]);
        let mut error = wrap_angle(desired - heading);
        // Reached, or passed close by (it is behind): on to the next waypoint, no circling.
        let passed = error.abs() > 1.75 && distance < 0.25 * roam / params.waypoint_grid as f64;
        if distance < 0.05 * roam || passed {
            target = waypoints.next(position, rng);
            error = wrap_angle((target[1] - position[1]).atan2(target[0] - position[0]) - heading);
        }
        let moving = 0.25 + 0.75 * speed.value.clamp(0.0, 1.0);
        let wanted_turn = (4.0 * error / params.turn_rate.to_radians()).clamp(-1.0, 1.0) * moving;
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
        position = [
            position[0] + step * heading.cos(),
            position[1] + step * heading.sin(),
        ];
        phase += step / params.stride;
        out.push(Signals {
            position,
            heading,
            turn: turn_now,
            speed: speed_now,
            phase,
            rear: rear.step(targets.rear, dt).clamp(0.0, 1.0),
            look: [
                look[0].step(targets.look[0], dt),
                look[1].step(targets.look[1], dt),
            ],
            behaviour,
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
}

fn behaviour_targets(behaviour: Behaviour, rng: &mut Rng) -> Targets {
    let (speed, rear, look_pitch) = match behaviour {
        Behaviour::Walk => (rng.range(0.7, 1.0), 0.0, 0.1),
        Behaviour::Pause => (0.0, 0.0, rng.range(-0.3, 0.3)),
        Behaviour::Rear => (0.0, rng.range(0.75, 1.0), -0.7),
        Behaviour::Explore => (rng.range(0.15, 0.3), 0.0, 0.7),
    };
    Targets {
        speed,
        rear,
        look: [0.0, look_pitch],
        look_pitch,
    }
}

fn next_behaviour(params: &MotionParams, current: Behaviour, rng: &mut Rng) -> Behaviour {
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
        (Behaviour::Rear, weight(Behaviour::Rear, params.rear)),
        (
            Behaviour::Explore,
            weight(Behaviour::Explore, params.explore),
        ),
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

/// Waypoints: every cell of a grid over the roaming square once per tour, tours ordered
/// greedily (nearest next cell) so the agent sweeps the arena without long crossings.
struct WaypointTour {
    grid: usize,
    roam: f64,
    pending: Vec<usize>,
}

impl WaypointTour {
    fn new(grid: usize, roam: f64) -> WaypointTour {
        WaypointTour {
            grid,
            roam,
            pending: Vec::new(),
        }
    }

    fn cells(&self) -> usize {
        self.grid * self.grid
    }

    fn cell_centre(&self, cell: usize) -> [f64; 2] {
        let side = self.roam / self.grid as f64;
        let centre = |i: usize| -self.roam / 2.0 + (i as f64 + 0.5) * side;
        [centre(cell % self.grid), centre(cell / self.grid)]
    }

    fn random_point_in_cell(&self, cell: usize, rng: &mut Rng) -> [f64; 2] {
        let spread = self.roam / self.grid as f64 / 6.0;
        let [x, y] = self.cell_centre(cell);
        [
            x + rng.range(-spread, spread),
            y + rng.range(-spread, spread),
        ]
    }

    fn next(&mut self, from: [f64; 2], rng: &mut Rng) -> [f64; 2] {
        if self.pending.is_empty() {
            self.pending = (0..self.cells()).collect();
            rng.shuffle(&mut self.pending);
        }
        let distance = |cell: usize| {
            let c = self.cell_centre(cell);
            (c[0] - from[0]).powi(2) + (c[1] - from[1]).powi(2)
        };
        // Nearest pending cell, skipping the one the agent stands in; ties keep shuffled order.
        let side = self.roam / self.grid as f64;
        let candidates: Vec<usize> = (0..self.pending.len())
            .filter(|&i| {
                self.pending.len() == 1 || distance(self.pending[i]) > (0.5 * side).powi(2)
            })
            .collect();
        let pick = candidates
            .iter()
            .copied()
            .min_by(|&a, &b| distance(self.pending[a]).total_cmp(&distance(self.pending[b])))
            .unwrap_or(0);
        let cell = self.pending.swap_remove(pick);
        self.random_point_in_cell(cell, rng)
    }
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
