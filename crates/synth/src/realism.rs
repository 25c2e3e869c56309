//! How far the synthetic benchmark departs from a clean studio: motion that breaks the
//! method's priors (backing up, sidestepping, turning on the spot, resting, grooming, bends),
//! light and sensor effects (auto-exposure, drift, flicker, noise, tinted shadows, video
//! compression) and distractors (wall reflections, bedding, an experimenter's hand).
//!
//! [`Realism::default`] is the default benchmark; [`Realism::clean`] switches every effect
//! off and writes, seed for seed, what the generator wrote before these options existed.
//! Every effect is deterministic in the dataset's seed.

/// Every realism setting of a synthetic dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Realism {
    /// What the subject does.
    pub motion: MotionRealism,
    /// Light, camera and compression.
    pub imaging: Imaging,
    /// What else moves in the views.
    pub distractors: Distractors,
}

/// Behaviour beyond walking head first.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionRealism {
    /// Share of the travelled distance covered backwards, in [0, 1) (bouts of backing up).
    pub backward: f64,
    /// Share of the travelled distance covered sideways, in [0, 1) (sidesteps).
    pub sideways: f64,
    /// Relative frequency of turning on the spot (the skeleton's walk, pause, rear and
    /// explore frequencies are on the same scale).
    pub pivot: f64,
    /// Relative frequency of long rests: several seconds nearly still.
    pub rest: f64,
    /// Relative frequency of grooming: seated, head and forelimbs busy, body still.
    pub groom: f64,
    /// Pose variation beyond heading, 0 (the clean benchmark's) and up: lateral bends of the
    /// body, head and tail, rears from a crouch to a full stretch and (1 + this) times as
    /// frequent, larger slow movements of every joint.
    pub pose: f64,
}

/// Light, sensor and compression.
#[derive(Clone, Debug, PartialEq)]
pub struct Imaging {
    /// Auto-exposure: each camera's gain wanders by up to this fraction (and dips when a bright
    /// hand enters its view), and cameras differ in gain and white balance by half of it.
    pub exposure: f64,
    /// Slow lighting drift over a session: the light's strength moves by up to this fraction.
    pub drift: f64,
    /// Flicker (mains light against the frame rate): a fast brightness ripple of this amplitude.
    pub flicker: f64,
    /// Sensor noise: standard deviation at mid-grey, in 8-bit levels (shot noise grows with
    /// brightness, read noise stays in the dark).
    pub noise: f64,
    /// Colour cast of shadows, in [0, 1]: 0 dims every channel alike (grey shadows), 1 dims red
    /// most and blue least (shadows lit by a bluish ambient light).
    pub shadow_tint: f64,
    /// Constant rate factor of the H.264 videos (lower is better quality; 23 is x264's default,
    /// the clean benchmark's videos use 15).
    pub crf: u8,
    /// Share of the first camera's frames it loses, in bursts of 0.2-1 s recorded black, in
    /// [0, 1) ([`crate::generator::dropout`]).
    pub dropped: f64,
}

/// Distractors in the views: foreground that is not the subject.
#[derive(Clone, Debug, PartialEq)]
pub struct Distractors {
    /// Reflectance of the arena's walls: the subject is mirrored in them at this strength.
    pub reflections: f64,
    /// Bedding patches on the arena floor; the subject pushes them about when it passes.
    pub bedding: usize,
    /// Visits of an experimenter's gloved hand per minute of recording (each lasts 1-2.5 s).
    pub hands_per_minute: f64,
}

impl Realism {
    /// Every effect off: the benchmark as it was before these options.
    pub fn clean() -> Realism {
        Realism {
            motion: MotionRealism {
                backward: 0.0,
                sideways: 0.0,
                pivot: 0.0,
                rest: 0.0,
                groom: 0.0,
                pose: 0.0,
            },
            imaging: Imaging {
                exposure: 0.0,
                drift: 0.0,
                flicker: 0.0,
                noise: 0.0,
                shadow_tint: 0.0,
                crf: CLEAN_CRF,
                dropped: 0.0,
            },
            distractors: Distractors {
                reflections: 0.0,
                bedding: 0,
                hands_per_minute: 0.0,
            },
        }
    }

    /// True when every effect is off.
    pub fn is_clean(&self) -> bool {
        *self == Realism::clean()
    }

    /// Checks every value's range; the message names the setting.
    pub fn check(&self) -> Result<(), String> {
        let m = &self.motion;
        let i = &self.imaging;
        let d = &self.distractors;
        let unit = |name: &str, v: f64| {
            if (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} must be in [0, 1), got {v}"))
            }
        };
        let non_negative = |name: &str, v: f64, most: f64| {
            if v.is_finite() && (0.0..=most).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} must be between 0 and {most}, got {v}"))
            }
        };
        unit("backward", m.backward)?;
        unit("sideways", m.sideways)?;
        if m.backward + m.sideways >= 0.9 {
            return Err(format!(
                "backward + sideways must leave some forward travel (below 0.9), got {}",
                m.backward + m.sideways
            ));
        }
        non_negative("pivot", m.pivot, 10.0)?;
        non_negative("rest", m.rest, 10.0)?;
        non_negative("groom", m.groom, 10.0)?;
        non_negative("pose variation", m.pose, 3.0)?;
        non_negative("exposure", i.exposure, 0.5)?;
        non_negative("drift", i.drift, 0.5)?;
        non_negative("flicker", i.flicker, 0.2)?;
        non_negative("noise", i.noise, 40.0)?;
        non_negative("shadow tint", i.shadow_tint, 1.0)?;
        unit("dropped frames", i.dropped)?;
        if i.crf > 51 {
            return Err(format!("crf must be between 0 and 51, got {}", i.crf));
        }
        non_negative("reflections", d.reflections, 0.6)?;
        if d.bedding > 200 {
            return Err(format!(
                "bedding must be at most 200 patches, got {}",
                d.bedding
            ));
        }
        non_negative("hands per minute", d.hands_per_minute, 30.0)
    }

    /// One line per group for the dataset's README.
    pub fn describe(&self) -> Vec<String> {
        if self.is_clean() {
            return vec![
                "Realism: clean (the subject walks head first, fixed light, no noise, grey \
                 shadows, no distractors)."
                    .to_string(),
            ];
        }
        let m = &self.motion;
        let i = &self.imaging;
        let d = &self.distractors;
        vec![
            format!(
                "Motion: {:.0} % of the travel backwards and {:.0} % sideways, turns on the \
                 spot (frequency {}), rests ({}), grooming ({}), pose variation {}.",
                100.0 * m.backward,
                100.0 * m.sideways,
                m.pivot,
                m.rest,
                m.groom,
                m.pose
            ),
            format!(
                "Light and sensor: auto-exposure {:.0} %, lighting drift {:.0} %, flicker \
                 {:.0} %, noise {} levels at mid-grey, shadow tint {}, videos at CRF {}{}.",
                100.0 * i.exposure,
                100.0 * i.drift,
                100.0 * i.flicker,
                i.noise,
                i.shadow_tint,
                i.crf,
                if i.dropped > 0.0 {
                    format!(
                        ", the first camera losing {:.0} % of its frames (black)",
                        100.0 * i.dropped
                    )
                } else {
                    String::new()
                }
            ),
            format!(
                "Distractors: wall reflections {:.0} %, {} bedding patches, {} hand visits per \
                 minute.",
                100.0 * d.reflections,
                d.bedding,
                d.hands_per_minute
            ),
        ]
    }
}

/// The CRF of the clean benchmark's videos.
pub const CLEAN_CRF: u8 = data::video::QUALITY_CRF;

impl Default for Realism {
    fn default() -> Realism {
        Realism {
            motion: MotionRealism {
                backward: 0.25,
                sideways: 0.05,
                pivot: 0.12,
                rest: 0.1,
                groom: 0.07,
                pose: 1.5,
            },
            imaging: Imaging {
                exposure: 0.15,
                drift: 0.2,
                flicker: 0.03,
                noise: 3.0,
                shadow_tint: 0.6,
                crf: 23,
                dropped: 0.0,
            },
            distractors: Distractors {
                reflections: 0.25,
                bedding: 24,
                hands_per_minute: 2.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_is_clean_and_the_default_is_not() {
        assert!(Realism::clean().is_clean());
        assert!(!Realism::default().is_clean());
        assert!(Realism::clean().check().is_ok());
        assert!(Realism::default().check().is_ok());
    }

    #[test]
    fn out_of_range_values_name_the_setting() {
        let mut r = Realism::default();
        r.motion.backward = 1.2;
        assert!(r.check().unwrap_err().contains("backward"));
        let mut r = Realism::default();
        r.motion.backward = 0.6;
        r.motion.sideways = 0.4;
        assert!(r.check().unwrap_err().contains("forward travel"));
        let mut r = Realism::default();
        r.imaging.noise = f64::NAN;
        assert!(r.check().unwrap_err().contains("noise"));
        let mut r = Realism::default();
        r.imaging.crf = 60;
        assert!(r.check().unwrap_err().contains("crf"));
    }
}
