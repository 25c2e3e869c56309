//! Articulated skeleton descriptions (TOML): joints, parents, rest offsets, body-part shapes,
//! joint limits, colours, behaviour channels, plus the scene and motion defaults of the agent.

use data::project;
use data::DataError;
use geometry::units::LengthUnit;
use serde::{Deserialize, Serialize};
use std::path::Path;
use validate::{order_parents_first, validate_values};

mod validate;

/// Built-in skeletons: (name, TOML text).
pub const BUILTIN: [(&str, &str); 2] = [
    ("rodent", include_str!("../../skeletons/rodent.toml")),
    ("human", include_str!("../../skeletons/human.toml")),
];

/// The body part drawn for a joint: it spans the bone from the parent joint to this joint.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Part {
    /// Nothing is drawn.
    #[default]
    None,
    /// A cylinder with hemispherical caps around the bone.
    Capsule {
        /// Radius of the cylinder and caps, world units.
        radius: f64,
    },
    /// An ellipsoid around the bone's midpoint; along the bone it reaches a little past both
    /// joints.
    Ellipsoid {
        /// `[sideways, upwards]` semi-axes, world units.
        radii: [f64; 2],
    },
    /// A sphere centred on the joint.
    Sphere {
        /// Radius, world units.
        radius: f64,
    },
}

/// Surface pattern of a body part, in the part's own coordinates (it moves with the body).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Texture {
    /// Uniform colour.
    Plain,
    /// Fine fur-like brightness noise.
    #[default]
    Fur,
    /// Bands across the bone.
    Stripes,
    /// Blotches.
    Spots,
}

/// One joint as written in the TOML file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Joint name (unique; the ground truth's column prefix).
    pub name: String,
    /// Parent joint name; absent for the single root.
    #[serde(default)]
    pub parent: Option<String>,
    /// Rest offset from the parent in the parent's frame (x forward, y left, z up); for the
    /// root, its rest position above the floor origin.
    pub offset: [f64; 3],
    /// Limits of the joint's rotation about its x (roll), y (pitch), z (yaw) axes, degrees.
    #[serde(default = "free_limits")]
    pub limits: [[f64; 2]; 3],
    /// The body part drawn along the bone to this joint.
    #[serde(default)]
    pub part: Part,
    /// RGB colour of the part.
    #[serde(default = "grey")]
    pub colour: [u8; 3],
    /// Surface pattern of the part.
    #[serde(default)]
    pub texture: Texture,
    /// True for joints that touch the floor (paws, feet).
    #[serde(default)]
    pub contact: bool,
    /// Behaviour channels: degrees about (x, y, z) added by each motion signal.
    #[serde(default)]
    pub gait: [f64; 3],
    /// Phase of this joint in the gait cycle, in cycles.
    #[serde(default)]
    pub gait_phase: f64,
    /// Flexion during the swing half of the gait cycle (lifts the paw).
    #[serde(default)]
    pub gait_flex: [f64; 3],
    /// Rearing (rodent) or reaching (human) pose.
    #[serde(default)]
    pub rear: [f64; 3],
    /// Looking around: x and z follow the look-yaw signal, y the look-pitch signal.
    #[serde(default)]
    pub look: [f64; 3],
    /// Bending into turns (per unit of normalized turn rate).
    #[serde(default)]
    pub turn: [f64; 3],
    /// Amplitude of slow random movement.
    #[serde(default)]
    pub wander: [f64; 3],
    /// Grooming pose (seated, head down, forelimbs to the face); used by the benchmark's
    /// realism only.
    #[serde(default)]
    pub groom: [f64; 3],
    /// Lateral bend of the body (per unit of the bend signal, positive to the left); used by
    /// the benchmark's realism only.
    #[serde(default)]
    pub bend: [f64; 3],
    /// Scratching with a hind limb: a joint offset to one side takes it when that side
    /// scratches, a joint on the midline takes it towards the scratching side (left
    /// positive); used by the benchmark's realism only.
    #[serde(default)]
    pub scratch: [f64; 3],
}

fn free_limits() -> [[f64; 2]; 3] {
    [[-180.0, 180.0]; 3]
}

fn grey() -> [u8; 3] {
    [150, 150, 150]
}

/// Scene defaults that suit the agent's size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDefaults {
    /// Arena (room) side, world units; also the model's cube side.
    pub arena: f64,
    /// Height of the arena walls, world units.
    pub wall_height: f64,
    /// Side of the square the agent roams, as a fraction of the arena.
    #[serde(default = "default_roam")]
    pub roam: f64,
    /// Tallest the agent gets (rearing, reaching), for framing the cameras.
    pub agent_height: f64,
    /// Frames per second of the rendered views.
    pub fps: f64,
    /// Frames per session.
    pub frames: usize,
    /// Suggested gap between the two frames of a training pair, frames.
    pub frame_gap: usize,
    /// Camera circle radius as a fraction of the arena side.
    pub camera_distance: f64,
    /// Camera height as a fraction of the arena side.
    pub camera_height: f64,
    /// Azimuth of the first camera, degrees (0: facing the middle of a wall, 45: from a corner).
    #[serde(default)]
    pub camera_azimuth: f64,
    /// Floor tile side, world units.
    pub floor_tile: f64,
    /// RGB colour of the floor (its tiles alternate around it).
    pub floor_colour: [u8; 3],
    /// RGB colour of the walls.
    pub wall_colour: [u8; 3],
}

fn default_roam() -> f64 {
    0.8
}

/// Parameters of the behaviour generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionParams {
    /// Top locomotion speed, world units per second.
    pub walk_speed: f64,
    /// Distance covered per gait cycle at top speed.
    pub stride: f64,
    /// Largest heading rate, degrees per second.
    pub turn_rate: f64,
    /// Relative frequency of walking (the four frequencies need not sum to 1).
    pub walk: f64,
    /// Relative frequency of pausing.
    pub pause: f64,
    /// Relative frequency of rearing (rodent) or reaching (human).
    pub rear: f64,
    /// Relative frequency of exploring with the head down.
    pub explore: f64,
    /// Waypoints are drawn from a grid x grid partition of the roaming square.
    #[serde(default = "default_grid")]
    pub waypoint_grid: usize,
}

fn default_grid() -> usize {
    4
}

/// Per-subject variation ("subjects" differ in proportions and coat).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variation {
    /// Largest relative change of bone lengths and radii (0.1 = +-10 %).
    pub proportion: f64,
    /// Largest relative change of each colour channel.
    pub colour: f64,
}

/// A skeleton file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkeletonFile {
    /// The skeleton's name (`rodent`, `human`, ...).
    pub name: String,
    /// Unit of every length in the file (`"mm"` when absent).
    #[serde(default = "default_units")]
    pub units: LengthUnit,
    /// Scene defaults for this agent.
    pub scene: SceneDefaults,
    /// Behaviour generator parameters.
    pub motion: MotionParams,
    /// How subjects differ.
    pub variation: Variation,
    /// The joints, in any order.
    pub joints: Vec<JointSpec>,
}

fn default_units() -> LengthUnit {
    LengthUnit::Millimetre
}

/// A validated skeleton: joints ordered parents-first, parent indices resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// The skeleton's name.
    pub name: String,
    /// Unit of every world length of the agent and its scene.
    pub units: LengthUnit,
    /// Scene defaults for this agent.
    pub scene: SceneDefaults,
    /// Behaviour generator parameters.
    pub motion: MotionParams,
    /// How subjects differ.
    pub variation: Variation,
    /// Joints, every parent before its children.
    pub joints: Vec<JointSpec>,
    /// Parent index per joint (`None` for the root, index 0).
    pub parents: Vec<Option<usize>>,
    /// The TOML text it was read from.
    pub source: String,
}

impl Skeleton {
    /// A built-in skeleton by name, or a skeleton TOML file when `name` is an existing path.
    pub fn builtin_or_file(name: &str) -> Result<Skeleton, DataError> {
        if let Some((_, text)) = BUILTIN.iter().find(|(builtin, _)| *builtin == name) {
            return Skeleton::parse(text, name);
        }
        let path = Path::new(name);
        if path.is_file() {
            let text = std::fs::read_to_string(path).map_err(|e| DataError::io(path, e))?;
            return Skeleton::parse(&text, name);
        }
        Err(DataError::UnknownSkeleton(name.to_string()))
    }

    /// Parses and validates a skeleton TOML text; `source_name` names it in errors.
    pub fn parse(text: &str, source_name: &str) -> Result<Skeleton, DataError> {
        let file: SkeletonFile =
            toml::from_str(text).map_err(|e| DataError::toml_syntax(source_name, e))?;
        let fail = |message: String| DataError::Skeleton {
            source_name: source_name.to_string(),
            message,
        };
        validate_values(&file).map_err(fail)?;
        let (joints, parents) = order_parents_first(&file.joints).map_err(fail)?;
        Ok(Skeleton {
            name: file.name,
            units: file.units,
            scene: file.scene,
            motion: file.motion,
            variation: file.variation,
            joints,
            parents,
            source: text.to_string(),
        })
    }

    /// Joint names in order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when there is no joint (never for a validated skeleton).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }
}

/// The bones of the true skeleton (pairs of indices into `joint_names`, parent first) from the
/// dataset's `skeleton.toml` (what `synth` writes), matched to the ground truth's joints by
/// name; `None` without the file or when a bone's joint is not among `joint_names`.
pub fn read_bones(root: &Path, joint_names: &[String]) -> Option<Vec<(usize, usize)>> {
    let path = root.join(project::SKELETON);
    let text = std::fs::read_to_string(&path).ok()?;
    let skeleton = Skeleton::parse(&text, &path.display().to_string()).ok()?;
    let index = |name: &str| joint_names.iter().position(|n| n == name);
    skeleton
        .parents
        .iter()
        .enumerate()
        .filter_map(|(j, parent)| parent.map(|p| (p, j)))
        .map(|(p, j)| {
            Some((
                index(&skeleton.joints[p].name)?,
                index(&skeleton.joints[j].name)?,
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_with_expected_joint_counts() {
        let rodent = Skeleton::builtin_or_file("rodent").unwrap();
        assert!((18..=22).contains(&rodent.len()), "{}", rodent.len());
        let human = Skeleton::builtin_or_file("human").unwrap();
        assert_eq!(human.len(), 17);
        for skeleton in [&rodent, &human] {
            assert_eq!(skeleton.parents[0], None);
            for (i, parent) in skeleton.parents.iter().enumerate().skip(1) {
                assert!(parent.unwrap() < i);
            }
        }
    }

    fn with_joints(joints: &str) -> String {
        let rodent = BUILTIN[0].1;
        let head = rodent.split("[[joints]]").next().unwrap();
        format!("{head}{joints}")
    }

    #[test]
    fn cycles_unknown_parents_and_duplicates_are_rejected() {
        let root = "[[joints]]\nname = \"root\"\noffset = [0, 0, 50]\n";
        let cycle = with_joints(&format!(
            "{root}[[joints]]\nname = \"a\"\nparent = \"b\"\noffset = [1, 0, 0]\n[[joints]]\nname = \"b\"\nparent = \"a\"\noffset = [1, 0, 0]\n"
        ));
        let error = Skeleton::parse(&cycle, "cycle.toml")
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("cycle") && error.contains("cycle.toml"),
            "{error}"
        );
        let unknown = with_joints(&format!(
            "{root}[[joints]]\nname = \"a\"\nparent = \"zz\"\noffset = [1, 0, 0]\n"
        ));
        let error = Skeleton::parse(&unknown, "u.toml").unwrap_err().to_string();
        assert!(error.contains("unknown parent zz"), "{error}");
        let twice = with_joints(&format!("{root}{root}"));
        assert!(Skeleton::parse(&twice, "d.toml")
            .unwrap_err()
            .to_string()
            .contains("twice"));
    }

    #[test]
    fn units_are_read_typed_and_an_unknown_one_is_named() {
        assert_eq!(
            Skeleton::builtin_or_file("rodent").unwrap().units,
            LengthUnit::Millimetre
        );
        let rodent = BUILTIN[0].1;
        assert!(rodent.contains("units = \"mm\""));
        let metres = rodent.replacen("units = \"mm\"", "units = \"m\"", 1);
        assert_eq!(
            Skeleton::parse(&metres, "m.toml").unwrap().units,
            LengthUnit::Metre
        );
        let furlong = rodent.replacen("units = \"mm\"", "units = \"furlong\"", 1);
        let error = Skeleton::parse(&furlong, "f.toml").unwrap_err().to_string();
        assert!(
            error.contains("f.toml") && error.contains("unknown length unit \"furlong\""),
            "{error}"
        );
    }

    #[test]
    fn children_listed_before_parents_are_reordered() {
        let text = with_joints(
            "[[joints]]\nname = \"tip\"\nparent = \"mid\"\noffset = [1, 0, 0]\n[[joints]]\nname = \"mid\"\nparent = \"root\"\noffset = [1, 0, 0]\n[[joints]]\nname = \"root\"\noffset = [0, 0, 9]\n",
        );
        let skeleton = Skeleton::parse(&text, "t").unwrap();
        assert_eq!(skeleton.joint_names(), vec!["root", "mid", "tip"]);
        assert_eq!(skeleton.parents, vec![None, Some(0), Some(1)]);
    }

    #[test]
    fn unknown_preset_names_the_choices() {
        let error = Skeleton::builtin_or_file("zebra").unwrap_err().to_string();
        assert!(
            error.contains("zebra") && error.contains("rodent"),
            "{error}"
        );
    }
}
