//! The experiment file as written (TOML): its name, `[defaults]`, `[[datasets]]` and
//! `[[variants]]`, read with unknown keys refused (a misspelt key would otherwise be ignored
//! in silence) and its names checked. [`crate::grid`] turns it into runs.
//!
//! [`Defaults`] and [`VariantSpec`] list the same settings each rather than share one
//! flattened struct: serde cannot refuse unknown keys through `flatten`.

use crate::error::ExperimentError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A whole experiment file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// The experiment's name: the rows of its results carry it, and the default output folder
    /// is `runs/NAME`.
    pub name: String,
    /// What every variant uses unless it says otherwise.
    #[serde(default)]
    pub defaults: Defaults,
    /// The datasets the variants train on.
    #[serde(default)]
    pub datasets: Vec<DatasetSpec>,
    /// The variants; each runs once per seed.
    #[serde(default)]
    pub variants: Vec<VariantSpec>,
}

/// `[defaults]`: the settings of every variant that does not set them itself.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Defaults {
    /// Dataset name (default: the only dataset, when there is one).
    pub dataset: Option<String>,
    /// Preset name.
    pub preset: Option<String>,
    /// `--set` overrides of every run; a variant's own come after them (and so win).
    #[serde(default)]
    pub set: Vec<String>,
    /// Optimizer steps per run.
    pub steps: Option<u64>,
    /// libtorch intra-op threads per run.
    pub threads: Option<usize>,
    /// Seeds (`train.seed`); default `[0]`.
    pub seeds: Option<Vec<u64>>,
    /// Runs at once (the command line's `--jobs` wins); default 1.
    pub jobs: Option<usize>,
}

/// `[[datasets]]`: one dataset, made by `bkind3d synth` or one that exists.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// The name variants refer to it by.
    pub name: String,
    /// Arguments of `bkind3d synth` (without `--out`): the dataset is made once, in
    /// `OUT/datasets/NAME`.
    pub synth: Option<Vec<String>>,
    /// An existing dataset folder, relative to the experiment file.
    pub path: Option<PathBuf>,
    /// Run `bkind3d locate` on a made dataset once, right after `synth`: subject-centred
    /// variants need the subject's tracks, and runs side by side must not each make them.
    #[serde(default)]
    pub locate: bool,
}

/// `[[variants]]`: one setting to train, once per seed.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    /// The variant's name (its runs are in `OUT/runs/NAME/seed-S`).
    pub name: String,
    /// Dataset name (over `[defaults]`).
    pub dataset: Option<String>,
    /// Preset name (over `[defaults]`).
    pub preset: Option<String>,
    /// `--set` overrides, after those of `[defaults]`.
    #[serde(default)]
    pub set: Vec<String>,
    /// Optimizer steps per run (over `[defaults]`).
    pub steps: Option<u64>,
    /// libtorch intra-op threads per run (over `[defaults]`).
    pub threads: Option<usize>,
    /// Seeds (over `[defaults]`).
    pub seeds: Option<Vec<u64>>,
}

impl ExperimentFile {
    /// Reads and checks the experiment file at `path`.
    pub fn read(path: &Path) -> Result<ExperimentFile, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        ExperimentFile::parse(&text, path)
    }

    /// Parses and checks `text`, the experiment file at `path` (named in errors).
    pub fn parse(text: &str, path: &Path) -> Result<ExperimentFile, ExperimentError> {
        let file: ExperimentFile =
            toml::from_str(text).map_err(|source| ExperimentError::Toml {
                path: path.to_path_buf(),
                source,
            })?;
        file.check()
            .map_err(|message| ExperimentError::invalid(path, message))?;
        Ok(file)
    }

    /// Checks names and datasets: what the file says on its own, before any run is resolved.
    fn check(&self) -> Result<(), String> {
        check_name("name", &self.name)?;
        if self.datasets.is_empty() {
            return Err(
                "no [[datasets]]: give at least one (synth = [...] or path = \"...\")".into(),
            );
        }
        if self.variants.is_empty() {
            return Err("no [[variants]]: give at least one (name, preset, ...)".into());
        }
        check_unique("dataset", self.datasets.iter().map(|d| d.name.as_str()))?;
        check_unique("variant", self.variants.iter().map(|v| v.name.as_str()))?;
        for dataset in &self.datasets {
            let what = format!("dataset `{}`", dataset.name);
            match (&dataset.synth, &dataset.path) {
                (Some(args), None) => {
                    if let Some(bad) = args.iter().find(|a| *a == "--out" || *a == "--force") {
                        return Err(format!(
                            "{what}: synth arguments must not hold {bad} (the experiment chooses \
                             the folder, OUT/datasets/{}, and never replaces it)",
                            dataset.name
                        ));
                    }
                }
                (None, Some(_)) => {}
                _ => {
                    return Err(format!(
                        "{what}: give exactly one of synth = [...] and path"
                    ))
                }
            }
        }
        Ok(())
    }
}

/// A name that becomes a folder name: letters, digits, `-`, `_` and `.`, not starting with `.`.
pub fn check_name(what: &str, name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if name.is_empty() || name.starts_with('.') || !name.chars().all(allowed) {
        return Err(format!(
            "{what} `{name}`: use letters, digits, '-', '_' and '.' only (it names a folder), \
             not starting with '.'"
        ));
    }
    Ok(())
}

/// Each name valid as a folder and given once.
fn check_unique<'a>(what: &str, names: impl Iterator<Item = &'a str>) -> Result<(), String> {
    let mut seen = std::collections::BTreeSet::new();
    for name in names {
        check_name(what, name)?;
        if !seen.insert(name) {
            return Err(format!("{what} `{name}` is given twice"));
        }
    }
    Ok(())
}
