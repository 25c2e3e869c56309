//! Length units of calibrations and scenes, and the check that catches a calibration in
//! metres used with a scene configured in millimetres (or any such mismatch). This module
//! knows rigs, not calibration files: `calib::Calibration::check_units` adds the unit a
//! file format declares.

use crate::Rig;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// A unit of length for world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LengthUnit {
    /// Millimetres (Rat7M, Human3.6M, DANNCE).
    Millimetre,
    /// Centimetres.
    Centimetre,
    /// Metres (Pose2Sim).
    Metre,
}

impl LengthUnit {
    /// Every unit, smallest first.
    pub const ALL: [LengthUnit; 3] = [
        LengthUnit::Millimetre,
        LengthUnit::Centimetre,
        LengthUnit::Metre,
    ];

    /// Length of one unit in metres.
    pub fn in_metres(self) -> f64 {
        match self {
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Centimetre => 1e-2,
            LengthUnit::Metre => 1.0,
        }
    }

    /// Short symbol: `mm`, `cm`, `m`.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Centimetre => "cm",
            LengthUnit::Metre => "m",
        }
    }

    /// Plural name: `millimetres`, ...
    pub fn plural(self) -> &'static str {
        match self {
            LengthUnit::Millimetre => "millimetres",
            LengthUnit::Centimetre => "centimetres",
            LengthUnit::Metre => "metres",
        }
    }

    /// Parses `mm`, `cm`, `m` (and the spelled-out names).
    pub fn parse(text: &str) -> Option<LengthUnit> {
        match text.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => {
                Some(LengthUnit::Millimetre)
            }
            "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => {
                Some(LengthUnit::Centimetre)
            }
            "m" | "metre" | "metres" | "meter" | "meters" => Some(LengthUnit::Metre),
            _ => None,
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// A unit name that [`LengthUnit::parse`] does not know.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown length unit {0:?}: use mm, cm or m")]
pub struct UnknownUnit(pub String);

impl FromStr for LengthUnit {
    type Err = UnknownUnit;

    fn from_str(text: &str) -> Result<LengthUnit, UnknownUnit> {
        LengthUnit::parse(text).ok_or_else(|| UnknownUnit(text.to_string()))
    }
}

/// Written as its symbol (`"mm"`), as config files hold it.
impl Serialize for LengthUnit {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.symbol())
    }
}

/// Read from any name [`LengthUnit::parse`] takes; an unknown one is an error saying which
/// names are known.
impl<'de> Deserialize<'de> for LengthUnit {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<LengthUnit, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// Camera-centre spread / scene size ratios accepted as consistent. Real rigs put their
/// cameras about 0.5 to 5 scene sizes apart; a unit slip moves the ratio by 10 to 1000.
pub const PLAUSIBLE_RATIO: (f64, f64) = (0.02, 50.0);

/// Calibration and scene disagree on the unit of length.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum UnitMismatch {
    /// The calibration states its unit and it is not the scene's.
    #[error(
        "the calibration is in {declared} but the scene is configured in {expected}: \
         convert the calibration (multiply translations by {factor}) or configure the scene in {declared}",
        declared = .declared.plural(),
        expected = .expected.plural()
    )]
    Declared {
        /// The unit the calibration format defines.
        declared: LengthUnit,
        /// The scene's unit.
        expected: LengthUnit,
        /// Factor taking calibration units to scene units.
        factor: f64,
    },
    /// The camera centres are implausibly far apart (or close) for the scene size.
    #[error(
        "camera centres span {spread:.4} units but the scene is {extent} {unit}: {guess}; \
         check the calibration's unit or the scene size",
        guess = match .likely {
            Some(u) => format!("the calibration looks like {}", u.plural()),
            None => "the calibration's unit does not fit the scene".to_string(),
        }
    )]
    Spread {
        /// Largest distance between two camera centres, in calibration units.
        spread: f64,
        /// Scene size in the expected unit.
        extent: f64,
        /// The expected unit.
        unit: LengthUnit,
        /// The unit that would make the spread plausible, if one does.
        likely: Option<LengthUnit>,
    },
}

/// Largest distance between two camera centres of the rig, in world units (0 for < 2 cameras).
pub fn centre_spread(rig: &Rig) -> f64 {
    let centres: Vec<_> = rig.cameras().iter().map(|c| c.centre()).collect();
    let mut spread: f64 = 0.0;
    for (i, a) in centres.iter().enumerate() {
        for b in &centres[i + 1..] {
            spread = spread.max((a - b).norm());
        }
    }
    spread
}

/// Checks that the rig's world units fit a scene `scene_extent` long in `unit` (e.g. the
/// side of the reconstruction cube, 1000 mm for Rat7M). Rigs with fewer than two distinct
/// camera centres cannot be checked and pass.
pub fn check_scene_units(
    rig: &Rig,
    scene_extent: f64,
    unit: LengthUnit,
) -> Result<(), UnitMismatch> {
    let spread = centre_spread(rig);
    if spread <= 0.0 || scene_extent.is_nan() || scene_extent <= 0.0 {
        return Ok(());
    }
    let plausible = |ratio: f64| ratio >= PLAUSIBLE_RATIO.0 && ratio <= PLAUSIBLE_RATIO.1;
    if plausible(spread / scene_extent) {
        return Ok(());
    }
    // The unit u for which spread (in u, converted to `unit`) is nearest to the scene size.
    let ratio_if = |u: LengthUnit| spread * u.in_metres() / unit.in_metres() / scene_extent;
    let likely = LengthUnit::ALL
        .into_iter()
        .filter(|&u| u != unit && plausible(ratio_if(u)))
        .min_by(|&a, &b| ratio_if(a).ln().abs().total_cmp(&ratio_if(b).ln().abs()));
    Err(UnitMismatch::Spread {
        spread,
        extent: scene_extent,
        unit,
        likely,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rigs::ring as rig;

    #[test]
    fn a_metre_rig_in_a_millimetre_scene_is_reported() {
        let metres = rig(1.05);
        let error = check_scene_units(&metres, 1000.0, LengthUnit::Millimetre).unwrap_err();
        assert_eq!(
            error,
            UnitMismatch::Spread {
                spread: centre_spread(&metres),
                extent: 1000.0,
                unit: LengthUnit::Millimetre,
                likely: Some(LengthUnit::Metre)
            }
        );
        let message = error.to_string();
        assert!(
            message.contains("camera centres span 2.1000 units but the scene is 1000 mm"),
            "{message}"
        );
        assert!(message.contains("looks like metres"), "{message}");
        assert_eq!(
            check_scene_units(&rig(1050.0), 1000.0, LengthUnit::Millimetre),
            Ok(())
        );
        assert_eq!(check_scene_units(&metres, 1.0, LengthUnit::Metre), Ok(()));
    }

    #[test]
    fn a_millimetre_rig_in_a_metre_scene_is_reported() {
        let error = check_scene_units(&rig(1500.0), 1.0, LengthUnit::Metre).unwrap_err();
        assert!(matches!(
            error,
            UnitMismatch::Spread {
                likely: Some(LengthUnit::Millimetre),
                ..
            }
        ));
    }

    #[test]
    fn units_parse_and_serialize_as_their_symbol() {
        assert_eq!("Metres".parse(), Ok(LengthUnit::Metre));
        assert_eq!(
            "furlong".parse::<LengthUnit>(),
            Err(UnknownUnit("furlong".into()))
        );
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Section {
            units: LengthUnit,
        }
        let text = toml::to_string(&Section {
            units: LengthUnit::Millimetre,
        })
        .unwrap();
        assert_eq!(text.trim(), "units = \"mm\"");
        let back: Section = toml::from_str("units = \"centimetres\"").unwrap();
        assert_eq!(back.units, LengthUnit::Centimetre);
        let error = toml::from_str::<Section>("units = \"furlong\"").unwrap_err();
        assert!(
            error
                .to_string()
                .contains("unknown length unit \"furlong\": use mm, cm or m"),
            "{error}"
        );
    }
}
