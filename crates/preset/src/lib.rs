//! Presets as data: named TOML files (`paper`, `cpu-small`, `cpu-room`, `smoke`, ...; one
//! may extend another) embedded in the binary, merged with an optional user TOML file and
//! `--set key.path=value` overrides, then resolved into typed configurations for the network
//! ([`model`]), the losses ([`loss`]) and the training loop ([`train`]). Torch-free: a run's
//! `config.toml` and every checkpoint hold a resolved preset, and the crates that only read
//! run folders parse it without the network.
//!
//! ```
//! // Resolve a preset with an override, and check what it says.
//! let preset = preset::Preset::resolve("smoke", None, &["model.keypoints=5".into()]).unwrap();
//! assert_eq!(preset.model.keypoints, 5);
//! assert_eq!(preset.model.pairs(), 10);
//! assert!(preset::preset_names().contains(&"paper"));
//! ```

#![warn(missing_docs)]

pub mod auto;
pub mod loss;
pub mod model;
pub mod train;

pub use loss::{LossConfig, PerceptualScaling, SilhouetteRegion};
pub use model::ModelConfig;
pub use train::TrainConfig;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The embedded presets: (name, TOML text).
const PRESETS: &[(&str, &str)] = &[
    ("paper", include_str!("presets/paper.toml")),
    ("fast", include_str!("presets/fast.toml")),
    ("cpu-small", include_str!("presets/cpu-small.toml")),
    ("cpu-small-vgg", include_str!("presets/cpu-small-vgg.toml")),
    ("cpu-room", include_str!("presets/cpu-room.toml")),
    ("cpu-subject", include_str!("presets/cpu-subject.toml")),
    ("smoke", include_str!("presets/smoke.toml")),
];

/// Why a preset could not be resolved.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    /// No embedded preset has this name.
    #[error("unknown preset '{name}' (known: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The embedded presets' names, comma-separated.
        known: String,
    },
    /// A user's configuration file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A configuration text is not TOML, or not of the expected tables.
    #[error("invalid TOML in {origin}: {source}")]
    Toml {
        /// Where the text came from (`preset 'paper'`, a file path, `resolved preset`).
        origin: String,
        /// The TOML error.
        #[source]
        source: toml::de::Error,
    },
    /// A `--set` override that is not `key.path=value`.
    #[error("override '{0}' is not of the form key.path=value")]
    OverrideSyntax(String),
    /// A key of a configuration file or override that the preset does not have.
    #[error("unknown configuration key '{key}' (from {origin}); it is not in the preset")]
    UnknownKey {
        /// The dotted key path.
        key: String,
        /// Where it came from (a file path, `--set key=value`).
        origin: String,
    },
    /// The merged tables do not form a preset (a missing key, a value of the wrong type).
    #[error("invalid configuration: {0}")]
    Deserialize(toml::de::Error),
    /// A preset could not be written as TOML.
    #[error("invalid configuration: {0}")]
    Serialize(toml::ser::Error),
    /// The network or loss configuration does not fit together.
    #[error(transparent)]
    Model(#[from] ConfigError),
    /// A training setting out of range (no steps, no batch, a learning rate <= 0, ...).
    #[error("invalid configuration: {0}")]
    Invalid(String),
}

/// A network or loss configuration whose values do not fit together (the message says which).
#[derive(Debug, thiserror::Error)]
#[error("invalid model configuration: {0}")]
pub struct ConfigError(pub String);

/// A fully resolved configuration: everything a run needs besides the data.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Name of the preset it was built from.
    pub name: String,
    /// Why `--preset auto` chose it (one line, the sizes compared); `None` for a preset named
    /// by the user.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choice: Option<String>,
    /// The network (`[model]` table).
    pub model: ModelConfig,
    /// The losses (`[loss]` table).
    pub loss: LossConfig,
    /// The training loop (`[train]` table).
    pub train: TrainConfig,
}

/// Names of the embedded presets.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(name, _)| *name).collect()
}

/// The TOML text of the embedded preset `name`.
pub fn preset_text(name: &str) -> Result<&'static str, PresetError> {
    PRESETS
        .iter()
        .find(|(known, _)| *known == name)
        .map(|(_, text)| *text)
        .ok_or_else(|| PresetError::Unknown {
            name: name.to_string(),
            known: preset_names().join(", "),
        })
}

impl Preset {
    /// Resolves preset `name`, then the TOML file `config` merged over it, then each
    /// `key.path=value` of `overrides` (value in TOML syntax; bare words are strings).
    /// Keys that the preset does not have are errors (typos would otherwise be ignored).
    pub fn resolve(
        name: &str,
        config: Option<&Path>,
        overrides: &[String],
    ) -> Result<Preset, PresetError> {
        let mut table = embedded_table(name)?;
        if let Some(path) = config {
            let text = std::fs::read_to_string(path).map_err(|source| PresetError::Read {
                path: path.to_path_buf(),
                source,
            })?;
            let origin = path.display().to_string();
            merge(&mut table, parse_table(&text, &origin)?, "", &origin)?;
        }
        for assignment in overrides {
            apply_override(&mut table, assignment)?;
        }
        table.insert("name".into(), toml::Value::String(name.to_string()));
        Preset::from_table(table)
    }

    /// Parses a resolved preset as written by [`Preset::to_toml`].
    pub fn from_toml(text: &str) -> Result<Preset, PresetError> {
        Preset::from_table(parse_table(text, "resolved preset")?)
    }

    /// The resolved preset as TOML (what a run's `config.toml` holds).
    pub fn to_toml(&self) -> Result<String, PresetError> {
        toml::to_string_pretty(self).map_err(PresetError::Serialize)
    }

    fn from_table(table: toml::Table) -> Result<Preset, PresetError> {
        let preset: Preset = toml::Value::Table(table)
            .try_into()
            .map_err(PresetError::Deserialize)?;
        preset.validate()?;
        Ok(preset)
    }

    fn validate(&self) -> Result<(), PresetError> {
        self.model.validate()?;
        self.loss.validate()?;
        let t = &self.train;
        let colour = t.colour_jitter.problem();
        let zoom = train::zoom_problem(t.zoom_in);
        let cameras = t.cameras.problem();
        let problems = [
            (t.steps == 0, "train.steps must be > 0"),
            (t.batch_size == 0, "train.batch_size must be > 0"),
            (
                t.checkpoint_every == 0,
                "train.checkpoint_every must be > 0",
            ),
            (
                !(t.settle_percent.is_finite() && t.settle_percent >= 0.0),
                "train.settle_percent must be a number >= 0 (0: off)",
            ),
            (
                t.grad_clip.is_nan() || t.grad_clip <= 0.0,
                "train.grad_clip must be a positive number",
            ),
            (
                !(t.optimizer.lr > 0.0 && t.edge_optimizer.lr > 0.0),
                "learning rates must be positive numbers",
            ),
            (
                t.strongest_edge_floor
                    .is_some_and(|floor| !floor.is_finite()),
                "train.strongest_edge_floor must be a finite number or \"none\"",
            ),
            (colour.is_some(), colour.unwrap_or_default()),
            (zoom.is_some(), zoom.unwrap_or_default()),
            (cameras.is_some(), cameras.unwrap_or_default()),
            (
                t.zoom_in > 0.0 && self.model.cube != model::CubeMode::Subject,
                "train.zoom_in needs model.cube = \"subject\" (it shrinks the subject's cube)",
            ),
        ];
        match problems.iter().find(|(bad, _)| *bad) {
            Some((_, message)) => Err(PresetError::Invalid(message.to_string())),
            None => Ok(()),
        }
    }
}

/// The embedded preset `name` as a table: its own keys merged over the preset it names in
/// `extends = "..."`, if any (so a variant lists only what it changes).
fn embedded_table(name: &str) -> Result<toml::Table, PresetError> {
    extended_table(name, &preset_text)
}

/// [`embedded_table`] with the presets' texts from `text_of`.
fn extended_table(
    name: &str,
    text_of: &dyn Fn(&str) -> Result<&'static str, PresetError>,
) -> Result<toml::Table, PresetError> {
    let origin = format!("preset '{name}'");
    let mut own = parse_table(text_of(name)?, &origin)?;
    match own.remove("extends") {
        None => Ok(own),
        Some(toml::Value::String(base)) => {
            let mut table = extended_table(&base, text_of)?;
            merge(&mut table, own, "", &origin)?;
            Ok(table)
        }
        Some(other) => Err(PresetError::Invalid(format!(
            "{origin}: extends must be a preset name, not {other}"
        ))),
    }
}

fn parse_table(text: &str, origin: &str) -> Result<toml::Table, PresetError> {
    text.parse::<toml::Table>()
        .map_err(|source| PresetError::Toml {
            origin: origin.to_string(),
            source,
        })
}

/// Deep-merges `over` into `base`; every key of `over` must exist in `base`.
fn merge(
    base: &mut toml::Table,
    over: toml::Table,
    prefix: &str,
    origin: &str,
) -> Result<(), PresetError> {
    for (key, value) in over {
        let path = format!("{prefix}{key}");
        match (base.get_mut(&key), value) {
            (None, _) => {
                return Err(PresetError::UnknownKey {
                    key: path,
                    origin: origin.to_string(),
                })
            }
            (Some(toml::Value::Table(inner)), toml::Value::Table(value))
                if !is_variant_switch(inner, &value) =>
            {
                merge(inner, value, &format!("{path}."), origin)?
            }
            (Some(slot), value) => *slot = value,
        }
    }
    Ok(())
}

/// A one-key table is an enum choice (`frame_gap = { frames = 80 }`): a one-key table
/// with another key replaces it instead of merging into it.
fn is_variant_switch(base: &toml::Table, over: &toml::Table) -> bool {
    base.len() == 1 && over.len() == 1 && base.keys().ne(over.keys())
}

fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), PresetError> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| PresetError::OverrideSyntax(assignment.to_string()))?;
    let (key, raw) = (key.trim(), raw.trim());
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(PresetError::OverrideSyntax(assignment.to_string()));
    }
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let nested = key.rsplit('.').fold(value, |inner, part| {
        toml::Value::Table(toml::Table::from_iter([(part.to_string(), inner)]))
    });
    match nested {
        toml::Value::Table(over) => merge(table, over, "", &format!("--set {assignment}")),
        _ => Err(PresetError::OverrideSyntax(assignment.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::{FrameGap, OptimizerKind};

    #[test]
    fn every_embedded_preset_resolves() {
        for name in preset_names() {
            let preset = Preset::resolve(name, None, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(preset.name, name);
        }
        let paper = Preset::resolve("paper", None, &[]).unwrap();
        assert_eq!(paper.model.input_size, 256);
        assert_eq!(paper.model.heatmap_channels, 32);
        assert_eq!(paper.model.volume_side, 64);
        assert_eq!(paper.model.keypoints, 15);
        assert_eq!(paper.train.optimizer.kind, OptimizerKind::Sgd);
        assert_eq!(paper.train.optimizer.lr, 1e-3);
        assert_eq!(paper.train.optimizer.momentum, 0.9);
        assert_eq!(paper.train.optimizer.weight_decay, 1e-4);
        assert_eq!(paper.train.edge_optimizer.lr, 0.512);
        assert_eq!(paper.train.grad_clip, 10.0);
    }

    #[test]
    fn overrides_are_typed_and_nested() {
        let sets = [
            "train.steps=17".to_string(),
            "train.optimizer.kind=sgd".to_string(),
            "model.v2v.widths=[4, 8]".to_string(),
            "train.frame_gap.seconds=0.5".to_string(),
        ];
        let preset = Preset::resolve("cpu-small", None, &sets).unwrap();
        assert_eq!(preset.train.steps, 17);
        assert_eq!(preset.train.optimizer.kind, OptimizerKind::Sgd);
        assert_eq!(preset.model.v2v.widths, vec![4, 8]);
        assert_eq!(preset.train.frame_gap, FrameGap::Seconds(0.5));
        assert_eq!(preset.train.frame_gap.frames(30.0, 9), 15);
    }

    #[test]
    fn unknown_keys_and_bad_syntax_are_errors() {
        let typo = Preset::resolve("cpu-small", None, &["train.stpes=3".to_string()]);
        assert!(typo.unwrap_err().to_string().contains("train.stpes"));
        let syntax = Preset::resolve("cpu-small", None, &["train.steps".to_string()]);
        assert!(matches!(syntax, Err(PresetError::OverrideSyntax(_))));
        let invalid = Preset::resolve("cpu-small", None, &["train.steps=0".to_string()]);
        assert!(invalid.unwrap_err().to_string().contains("train.steps"));
        assert!(matches!(
            Preset::resolve("gpu-huge", None, &[]),
            Err(PresetError::Unknown { .. })
        ));
    }

    #[test]
    fn config_file_merges_over_the_preset_and_overrides_win() {
        let dir = std::env::temp_dir().join(format!("bkind3d-preset-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("mine.toml");
        std::fs::write(&file, "[train]\nbatch_size = 3\nsteps = 9\n").unwrap();
        let preset = Preset::resolve("cpu-small", Some(&file), &["train.steps=11".into()]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(preset.train.batch_size, 3);
        assert_eq!(preset.train.steps, 11);
        let base = Preset::resolve("cpu-small", None, &[]).unwrap();
        assert_eq!(preset.model, base.model);
    }

    #[test]
    fn resolved_preset_round_trips_through_toml() {
        let preset = Preset::resolve("paper", None, &["train.seed=5".into()]).unwrap();
        let back = Preset::from_toml(&preset.to_toml().unwrap()).unwrap();
        assert_eq!(back.model, preset.model);
        assert_eq!(back.loss, preset.loss);
        assert_eq!(back.train, preset.train);
    }

    #[test]
    fn the_edge_floor_is_none_or_a_number_through_toml_and_json() {
        let without = Preset::resolve("cpu-small", None, &[]).unwrap();
        assert_eq!(without.train.strongest_edge_floor, None);
        let with = Preset::resolve(
            "cpu-small",
            None,
            &["train.strongest_edge_floor=1.5".into()],
        )
        .unwrap();
        assert_eq!(with.train.strongest_edge_floor, Some(1.5));
        for preset in [&without, &with] {
            let back = Preset::from_toml(&preset.to_toml().unwrap()).unwrap();
            assert_eq!(back.train, preset.train);
            let json = serde_json::to_string(&preset.train).unwrap();
            assert_eq!(
                serde_json::from_str::<TrainConfig>(&json).unwrap(),
                preset.train
            );
        }
        let word = Preset::resolve(
            "cpu-small",
            None,
            &["train.strongest_edge_floor=never".into()],
        );
        assert!(word.unwrap_err().to_string().contains("never"));
        let old: toml::Table = without.to_toml().unwrap().parse().unwrap();
        let mut old_train = old["train"].as_table().unwrap().clone();
        old_train.remove("strongest_edge_floor");
        let old_train: TrainConfig = toml::Value::Table(old_train).try_into().unwrap();
        assert_eq!(old_train.strongest_edge_floor, None);
    }

    #[test]
    fn zoom_is_off_in_every_preset_needs_the_subject_cube_and_is_absent_in_old_runs() {
        for name in preset_names() {
            let preset = Preset::resolve(name, None, &[]).unwrap();
            assert_eq!(preset.train.zoom_in, 0.0, "{name}");
        }
        let on = [
            "model.cube=\"subject\"".to_string(),
            "train.zoom_in=0.25".to_string(),
        ];
        let preset = Preset::resolve("cpu-small", None, &on).unwrap();
        assert_eq!(preset.train.zoom_in, 0.25);
        let room = Preset::resolve("cpu-small", None, &on[1..]).unwrap_err();
        assert!(room.to_string().contains("model.cube"), "{room}");
        let far = Preset::resolve(
            "cpu-small",
            None,
            &[on[0].clone(), "train.zoom_in=2".into()],
        );
        assert!(far.unwrap_err().to_string().contains("zoom_in"));
        let old: toml::Table = preset.to_toml().unwrap().parse().unwrap();
        let mut old_train = old["train"].as_table().unwrap().clone();
        old_train.remove("zoom_in");
        let old_train: TrainConfig = toml::Value::Table(old_train).try_into().unwrap();
        assert_eq!(old_train.zoom_in, 0.0);
    }

    #[test]
    fn colour_jitter_is_off_in_every_preset_settable_and_absent_in_old_runs() {
        for name in preset_names() {
            let preset = Preset::resolve(name, None, &[]).unwrap();
            assert!(preset.train.colour_jitter.is_off(), "{name}");
        }
        let on = [
            "train.colour_jitter.brightness=0.3".to_string(),
            "train.colour_jitter.hue=0.05".to_string(),
        ];
        let preset = Preset::resolve("cpu-small", None, &on).unwrap();
        assert_eq!(preset.train.colour_jitter.brightness, 0.3);
        assert_eq!(preset.train.colour_jitter.hue, 0.05);
        assert!(!preset.train.colour_jitter.is_off());
        assert_eq!(
            Preset::from_toml(&preset.to_toml().unwrap()).unwrap().train,
            preset.train
        );
        let old: toml::Table = preset.to_toml().unwrap().parse().unwrap();
        let mut old_train = old["train"].as_table().unwrap().clone();
        old_train.remove("colour_jitter");
        let old_train: TrainConfig = toml::Value::Table(old_train).try_into().unwrap();
        assert!(old_train.colour_jitter.is_off());
        let hue = Preset::resolve("cpu-small", None, &["train.colour_jitter.hue=0.6".into()]);
        assert!(hue.unwrap_err().to_string().contains("hue"));
        let typo = Preset::resolve("cpu-small", None, &["train.colour_jitter.tint=0.1".into()]);
        assert!(typo.unwrap_err().to_string().contains("tint"));
    }

    #[test]
    fn camera_refinement_is_off_in_every_preset_settable_checked_and_absent_in_old_runs() {
        for name in preset_names() {
            let preset = Preset::resolve(name, None, &[]).unwrap();
            assert!(!preset.train.cameras.refine, "{name}");
        }
        let on = [
            "train.cameras.refine=true".to_string(),
            "train.cameras.rotation_prior_deg=0.5".to_string(),
        ];
        let preset = Preset::resolve("cpu-small", None, &on).unwrap();
        assert!(preset.train.cameras.refine);
        assert_eq!(preset.train.cameras.rotation_prior_deg, 0.5);
        let old: toml::Table = preset.to_toml().unwrap().parse().unwrap();
        let mut old_train = old["train"].as_table().unwrap().clone();
        old_train.remove("cameras");
        let old_train: TrainConfig = toml::Value::Table(old_train).try_into().unwrap();
        assert_eq!(old_train.cameras, train::CameraRefinement::default());
        assert!(!old_train.cameras.refine);
        for bad in [
            "train.cameras.shift_prior=0",
            "train.cameras.lr=-1",
            "train.cameras.prior_weight=-0.5",
        ] {
            let refused = Preset::resolve("cpu-small", None, &[bad.to_string()]);
            assert!(
                refused.unwrap_err().to_string().contains("train.cameras"),
                "{bad}"
            );
        }
    }

    #[test]
    fn our_losses_are_off_by_default_and_their_weights_checked() {
        type Weight = fn(&LossConfig) -> f64;
        let weights: [(&str, Weight); 2] = [
            ("w_silhouette", |l| l.w_silhouette),
            ("w_forward", |l| l.w_forward),
        ];
        for (field, weight) in weights {
            let with_ours = ["cpu-room", "cpu-subject"];
            for name in preset_names()
                .into_iter()
                .filter(|n| !with_ours.contains(n))
            {
                let preset = Preset::resolve(name, None, &[]).unwrap();
                assert_eq!(weight(&preset.loss), 0.0, "{name} {field}");
            }
            let on = [format!("loss.{field}=100.0")];
            let resolved = Preset::resolve("cpu-small", None, &on).unwrap();
            assert_eq!(weight(&resolved.loss), 100.0, "{field}");
            let subject = [on[0].clone(), "model.cube=\"subject\"".into()];
            assert!(Preset::resolve("cpu-small", None, &subject).is_ok());
            let negative = Preset::resolve("cpu-small", None, &[format!("loss.{field}=-1.0")]);
            assert!(negative.unwrap_err().to_string().contains(field));
            let old: toml::Table = Preset::resolve("cpu-small", None, &[])
                .unwrap()
                .to_toml()
                .unwrap()
                .parse()
                .unwrap();
            let mut old_loss = old["loss"].as_table().unwrap().clone();
            old_loss.remove(field);
            let old_loss: LossConfig = toml::Value::Table(old_loss).try_into().unwrap();
            assert_eq!(weight(&old_loss), 0.0, "{field}");
        }
    }

    #[test]
    fn the_forward_share_and_the_silhouette_region_default_to_the_first_losses_and_are_checked() {
        let small = Preset::resolve("cpu-small", None, &[]).unwrap();
        assert_eq!(small.loss.forward_share, 1.0);
        assert_eq!(small.loss.silhouette_region, SilhouetteRegion::All);
        let old: toml::Table = small.to_toml().unwrap().parse().unwrap();
        let mut old_loss = old["loss"].as_table().unwrap().clone();
        old_loss.remove("forward_share");
        old_loss.remove("silhouette_region");
        let old_loss: LossConfig = toml::Value::Table(old_loss).try_into().unwrap();
        assert_eq!(old_loss, small.loss);
        let sets = [
            "loss.forward_share=0.8".to_string(),
            "loss.silhouette_region=\"subject\"".into(),
        ];
        let changed = Preset::resolve("cpu-room", None, &sets).unwrap();
        assert_eq!(changed.loss.forward_share, 0.8);
        assert_eq!(changed.loss.silhouette_region, SilhouetteRegion::Subject);
        for share in ["0.5", "1.2", "nan"] {
            let set = [format!("loss.forward_share={share}")];
            let error = Preset::resolve("cpu-small", None, &set)
                .unwrap_err()
                .to_string();
            assert!(error.contains("forward_share"), "{share}: {error}");
        }
        let region = ["loss.silhouette_region=\"hand\"".to_string()];
        assert!(Preset::resolve("cpu-small", None, &region).is_err());
    }

    #[test]
    fn cpu_room_and_cpu_subject_are_cpu_small_with_our_losses_in_either_cube() {
        let losses = [
            "loss.w_silhouette=100.0".to_string(),
            "loss.w_forward=10.0".into(),
            "train.steps=3000".into(),
        ];
        let robust = [
            "loss.forward_share=0.8".to_string(),
            "loss.silhouette_region=\"subject\"".into(),
        ];
        let room_sets = [&losses[..], &robust[..]].concat();
        let subject_cube = "model.cube=\"subject\"".to_string();
        let subject_sets = [&losses[..], &[subject_cube]].concat();
        for (name, sets) in [("cpu-room", &room_sets[..]), ("cpu-subject", &subject_sets)] {
            let variant = Preset::resolve(name, None, &[]).unwrap();
            let small = Preset::resolve("cpu-small", None, sets).unwrap();
            assert_eq!(variant.name, name);
            assert_eq!(variant.model, small.model, "{name}");
            assert_eq!(variant.loss, small.loss, "{name}");
            assert_eq!(variant.train, small.train, "{name}");
        }
        let room = Preset::resolve("cpu-room", None, &[]).unwrap();
        assert_eq!(room.model.cube, crate::model::CubeMode::Room);
        let subject = Preset::resolve("cpu-subject", None, &[]).unwrap();
        assert_eq!(subject.model.cube, crate::model::CubeMode::Subject);
        let own: toml::Table = preset_text("cpu-subject").unwrap().parse().unwrap();
        assert_eq!(own["extends"].as_str(), Some("cpu-room"));
        let seeded = Preset::resolve("cpu-subject", None, &["train.seed=4".into()]).unwrap();
        assert_eq!(seeded.train.seed, 4);
        assert_eq!(seeded.loss.w_forward, 10.0);
        let typo = Preset::resolve("cpu-subject", None, &["loss.w_fowrard=1".into()]);
        assert!(typo.unwrap_err().to_string().contains("w_fowrard"));
    }

    #[test]
    fn a_variant_may_change_only_keys_its_base_has() {
        let texts = |name: &str| match name {
            "base" => Ok("[train]\nsteps = 5\nseed = 1\n"),
            "shorter" => Ok("extends = \"base\"\n[train]\nsteps = 2\n"),
            "typo" => Ok("extends = \"base\"\n[train]\nstpes = 2\n"),
            "numbered" => Ok("extends = 3\n"),
            "orphan" => Ok("extends = \"nowhere\"\n"),
            other => preset_text(other),
        };
        let shorter = extended_table("shorter", &texts).unwrap();
        assert_eq!(shorter["train"]["steps"].as_integer(), Some(2));
        assert_eq!(shorter["train"]["seed"].as_integer(), Some(1));
        assert!(!shorter.contains_key("extends"));
        let typo = extended_table("typo", &texts).unwrap_err();
        assert!(typo.to_string().contains("train.stpes"), "{typo}");
        assert!(typo.to_string().contains("preset 'typo'"), "{typo}");
        let numbered = extended_table("numbered", &texts).unwrap_err();
        assert!(numbered.to_string().contains("extends"), "{numbered}");
        let orphan = extended_table("orphan", &texts).unwrap_err();
        assert!(matches!(orphan, PresetError::Unknown { .. }), "{orphan}");
    }
}
