//! How a walking bout travels: legs backwards (backing away) and sideways (sidesteps) before
//! the walk forwards, as many on average as give the shares of the distance asked for.

use crate::realism::MotionRealism;
use data::rng::Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// Seconds of a leg lost to its speed building up from a stop, as measured: with it the
/// shares of travel come out about as asked for.
const SPEED_RAMP: f64 = 0.55;

/// How a leg of a walking bout travels relative to the heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum TravelMode {
    Forward,
    Backward,
    Sideways,
}

impl TravelMode {
    /// Mean distance of a leg over the top speed, for the numbers of legs: mean speed times
    /// mean duration less the time the speed takes to build up (forward legs are the
    /// skeleton's walks).
    fn mean_leg(self) -> f64 {
        let (speed, duration) = match self {
            TravelMode::Forward => (0.85, 3.25),
            TravelMode::Backward => (0.475, 1.65),
            TravelMode::Sideways => (0.35, 1.1),
        };
        speed * (duration - SPEED_RAMP)
    }

    /// Travel angle relative to the heading: backwards the turn nearer to `current`, sideways
    /// either side.
    pub(super) fn angle(self, current: f64, rng: &mut Rng) -> f64 {
        match self {
            TravelMode::Forward => 0.0,
            TravelMode::Backward => PI.copysign(current),
            TravelMode::Sideways => {
                if rng.uniform() < 0.5 {
                    FRAC_PI_2
                } else {
                    -FRAC_PI_2
                }
            }
        }
    }
}

/// One leg of a walking bout.
#[derive(Clone, Copy, Debug)]
pub(super) struct Leg {
    pub(super) mode: TravelMode,
    pub(super) duration: f64,
    pub(super) speed: f64,
}

/// How walking bouts are made of legs: before the walk forwards, legs backwards (backing
/// away) and sideways (sidesteps), as many on average as give the shares of the distance
/// travelled that were asked for.
pub(super) struct TravelModes {
    /// Mean number of backward and sideways legs per walking bout.
    legs: f64,
    /// Chance that such a leg goes backwards.
    backward: f64,
}

impl TravelModes {
    pub(super) fn new(realism: &MotionRealism) -> TravelModes {
        let forward_share = 1.0 - realism.backward - realism.sideways;
        // Distance of a whole bout over the top speed, when its forward leg is the given share.
        let bout = TravelMode::Forward.mean_leg() / forward_share;
        let backward = realism.backward * bout / TravelMode::Backward.mean_leg();
        let sideways = realism.sideways * bout / TravelMode::Sideways.mean_leg();
        let legs = backward + sideways;
        TravelModes {
            legs,
            backward: if legs > 0.0 { backward / legs } else { 0.0 },
        }
    }

    pub(super) fn forward_only(&self) -> bool {
        self.legs == 0.0
    }

    /// The legs of a bout whose forward walk lasts `duration` at `speed`, last first.
    pub(super) fn plan(&self, duration: f64, speed: f64, rng: &mut Rng) -> Vec<Leg> {
        let count = (self.legs + rng.uniform()).floor() as usize;
        let mut legs = vec![Leg {
            mode: TravelMode::Forward,
            duration,
            speed,
        }];
        for _ in 0..count {
            legs.push(if rng.uniform() < self.backward {
                Leg {
                    mode: TravelMode::Backward,
                    duration: rng.range(0.8, 2.5),
                    speed: rng.range(0.35, 0.6),
                }
            } else {
                Leg {
                    mode: TravelMode::Sideways,
                    duration: rng.range(0.6, 1.6),
                    speed: rng.range(0.25, 0.45),
                }
            });
        }
        legs
    }
}
