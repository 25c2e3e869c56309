//! The experiment expanded into its grid: every run (variant x seed) with its settings
//! resolved over `[defaults]`, every dataset with its folder, and the command lines of the
//! child processes that train and evaluate a run.

use crate::error::ExperimentError;
use crate::spec::{DatasetSpec, ExperimentFile, VariantSpec};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// One run of the grid: a variant at one seed, every setting resolved. Its fields are the
/// identity of a row of `results.jsonl`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunSpec {
    /// The variant's name.
    pub variant: String,
    /// The dataset's name.
    pub dataset: String,
    /// The preset trained.
    pub preset: String,
    /// `--set` overrides, `[defaults]`' first, then the variant's.
    pub set: Vec<String>,
    /// `train.seed`.
    pub seed: u64,
    /// Optimizer steps.
    pub steps: u64,
    /// libtorch intra-op threads of training and evaluation.
    pub threads: usize,
}

impl RunSpec {
    /// `variant seed S`, for messages.
    pub fn label(&self) -> String {
        format!("{} seed {}", self.variant, self.seed)
    }

    /// The run folder, relative to the experiment's output folder: `runs/VARIANT/seed-S`.
    pub fn relative_dir(&self) -> PathBuf {
        Path::new("runs")
            .join(&self.variant)
            .join(format!("seed-{}", self.seed))
    }

    /// `bkind3d train` arguments of a new run in `run` on the dataset at `data`.
    pub fn train_args(&self, data: &Path, run: &Path) -> Vec<OsString> {
        let mut args = strings(&["train", "--data"]);
        args.push(data.into());
        args.extend(strings(&["--preset", &self.preset]));
        for set in &self.set {
            args.extend(strings(&["--set", set]));
        }
        args.extend(strings(&["--set", &format!("train.seed={}", self.seed)]));
        args.extend(self.steps_and_threads());
        args.push("--out".into());
        args.push(run.into());
        args
    }

    /// `bkind3d train --resume` arguments of the unfinished run in `run`.
    pub fn resume_args(&self, run: &Path) -> Vec<OsString> {
        let mut args = strings(&["train", "--resume"]);
        args.push(run.into());
        args.extend(self.steps_and_threads());
        args
    }

    /// `bkind3d evaluate --json` arguments that score the run in `run` on `data`.
    pub fn evaluate_args(&self, data: &Path, run: &Path) -> Vec<OsString> {
        let mut args = strings(&["evaluate", "--run"]);
        args.push(run.into());
        args.push("--data".into());
        args.push(data.into());
        args.push("--json".into());
        args
    }

    fn steps_and_threads(&self) -> Vec<OsString> {
        strings(&[
            "--steps",
            &self.steps.to_string(),
            "--threads",
            &self.threads.to_string(),
        ])
    }
}

/// One dataset of the experiment and where it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DatasetPlan {
    /// Its name.
    pub name: String,
    /// `bkind3d synth` arguments that make it (without `--out`), or `None` for an existing
    /// dataset.
    pub synth: Option<Vec<String>>,
    /// Its folder: `OUT/datasets/NAME` when made, else the given path (relative to the
    /// experiment file).
    pub path: PathBuf,
    /// Whether a made dataset gets the localiser's tracks right after `synth`.
    pub locate: bool,
}

impl DatasetPlan {
    /// The `bkind3d synth` arguments that make it, `--out` included.
    pub fn synth_args(&self) -> Option<Vec<OsString>> {
        let synth = self.synth.as_ref()?;
        let mut args = strings(&["synth"]);
        args.extend(synth.iter().map(OsString::from));
        args.push("--out".into());
        args.push(self.path.clone().into());
        Some(args)
    }

    /// The `bkind3d locate` arguments run on a made dataset, when it asks for tracks.
    pub fn locate_args(&self) -> Option<Vec<OsString>> {
        (self.locate && self.synth.is_some()).then(|| {
            let mut args = strings(&["locate", "--data"]);
            args.push(self.path.clone().into());
            args
        })
    }
}

/// The experiment expanded: what to make and what to run, in order.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The experiment's name.
    pub name: String,
    /// The experiment file.
    pub file: PathBuf,
    /// The output folder: `datasets/`, `runs/`, `results.jsonl`, `results.md`.
    pub out: PathBuf,
    /// Runs at once.
    pub jobs: usize,
    /// Every dataset of the file, in its order.
    pub datasets: Vec<DatasetPlan>,
    /// Every run: variants in the file's order, each over its seeds in their order.
    pub runs: Vec<RunSpec>,
}

impl Plan {
    /// The plan of `experiment` (read from `file`), written to `out`; `jobs` (the command
    /// line's) over the file's.
    pub fn new(
        experiment: &ExperimentFile,
        file: &Path,
        out: &Path,
        jobs: Option<usize>,
    ) -> Result<Plan, ExperimentError> {
        let invalid = |message: String| ExperimentError::invalid(file, message);
        let base = file.parent().unwrap_or(Path::new(""));
        let datasets = experiment
            .datasets
            .iter()
            .map(|spec| dataset_plan(spec, base, out))
            .collect::<Vec<_>>();
        let mut runs = Vec::new();
        for variant in &experiment.variants {
            runs.extend(variant_runs(experiment, variant).map_err(invalid)?);
        }
        let jobs = jobs.or(experiment.defaults.jobs).unwrap_or(1);
        if jobs == 0 {
            return Err(invalid("jobs = 0: run at least one at a time".into()));
        }
        Ok(Plan {
            name: experiment.name.clone(),
            file: file.to_path_buf(),
            out: out.to_path_buf(),
            jobs,
            datasets,
            runs,
        })
    }

    /// The dataset named `name` (every run's dataset is one of the plan's).
    pub fn dataset(&self, name: &str) -> Option<&DatasetPlan> {
        self.datasets.iter().find(|d| d.name == name)
    }

    /// `OUT/results.jsonl`.
    pub fn results_path(&self) -> PathBuf {
        self.out.join(RESULTS_FILE)
    }

    /// `OUT/results.md`.
    pub fn table_path(&self) -> PathBuf {
        self.out.join(TABLE_FILE)
    }
}

/// The results file's name in the output folder.
pub const RESULTS_FILE: &str = "results.jsonl";
/// The table's name in the output folder.
pub const TABLE_FILE: &str = "results.md";

fn dataset_plan(spec: &DatasetSpec, base: &Path, out: &Path) -> DatasetPlan {
    let path = match &spec.path {
        Some(path) => base.join(path),
        None => out.join("datasets").join(&spec.name),
    };
    DatasetPlan {
        name: spec.name.clone(),
        synth: spec.synth.clone(),
        path,
        locate: spec.locate,
    }
}

/// The runs of `variant`, one per seed, its settings resolved over the defaults.
fn variant_runs(
    experiment: &ExperimentFile,
    variant: &VariantSpec,
) -> Result<Vec<RunSpec>, String> {
    let defaults = &experiment.defaults;
    let what = format!("variant `{}`", variant.name);
    let dataset = match (
        &variant.dataset,
        &defaults.dataset,
        experiment.datasets.as_slice(),
    ) {
        (Some(name), _, _) | (None, Some(name), _) => name.clone(),
        (None, None, [only]) => only.name.clone(),
        (None, None, _) => {
            return Err(format!(
                "{what}: no dataset (several are given: set dataset = \"NAME\" in the variant \
                 or in [defaults])"
            ))
        }
    };
    if !experiment.datasets.iter().any(|d| d.name == dataset) {
        return Err(format!(
            "{what}: dataset `{dataset}` is not one of [[datasets]]"
        ));
    }
    let preset = variant
        .preset
        .clone()
        .or_else(|| defaults.preset.clone())
        .ok_or_else(|| {
            format!("{what}: no preset (set preset = \"NAME\" in the variant or in [defaults])")
        })?;
    let steps = variant.steps.or(defaults.steps).ok_or_else(|| {
        format!("{what}: no steps (set steps = N in the variant or in [defaults])")
    })?;
    let threads = variant.threads.or(defaults.threads).ok_or_else(|| {
        format!(
            "{what}: no threads (set threads = N in the variant or in [defaults]: the thread \
             count changes results, so an experiment states it)"
        )
    })?;
    if steps == 0 || threads == 0 {
        return Err(format!("{what}: steps and threads must be at least 1"));
    }
    let set: Vec<String> = defaults.set.iter().chain(&variant.set).cloned().collect();
    for item in &set {
        let key = item.split_once('=').map(|(key, _)| key.trim());
        match key {
            None => return Err(format!("{what}: set `{item}` is not KEY=VALUE")),
            Some("train.seed" | "train.steps") => {
                return Err(format!(
                    "{what}: set `{item}`: use seeds = [...] and steps = N (the experiment sets \
                     train.seed and train.steps itself)"
                ))
            }
            Some(_) => {}
        }
    }
    let seeds = variant
        .seeds
        .clone()
        .or_else(|| defaults.seeds.clone())
        .unwrap_or_else(|| vec![0]);
    if seeds.is_empty() {
        return Err(format!("{what}: seeds = []: give at least one seed"));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(twice) = seeds.iter().find(|s| !seen.insert(**s)) {
        return Err(format!("{what}: seed {twice} is given twice"));
    }
    Ok(seeds
        .into_iter()
        .map(|seed| RunSpec {
            variant: variant.name.clone(),
            dataset: dataset.clone(),
            preset: preset.clone(),
            set: set.clone(),
            seed,
            steps,
            threads,
        })
        .collect())
}

fn strings(list: &[&str]) -> Vec<OsString> {
    list.iter().map(OsString::from).collect()
}

/// A command line as a shell would take it (arguments with spaces or quotes quoted), for
/// messages and `--dry-run`.
pub fn command_line(program: &str, args: &[OsString]) -> String {
    let mut line = program.to_string();
    for arg in args {
        let arg = arg.to_string_lossy();
        let plain = !arg.is_empty()
            && arg
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c));
        line.push(' ');
        if plain {
            line.push_str(&arg);
        } else {
            line.push_str(&format!("'{}'", arg.replace('\'', r"'\''")));
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
        name = "arena"
        [defaults]
        steps = 300
        threads = 1
        jobs = 2
        seeds = [0, 1, 2]
        set = ["loss.w_silhouette=100"]
        [[datasets]]
        name = "made"
        synth = ["--arena", "500"]
        locate = true
        [[datasets]]
        name = "given"
        path = "../data/rat"
        locate = true
        [[variants]]
        name = "room"
        dataset = "made"
        preset = "cpu-room"
        set = ["loss.w_forward=10"]
        [[variants]]
        name = "quick"
        dataset = "given"
        preset = "smoke"
        steps = 5
        threads = 2
        seeds = [7]
    "#;

    fn plan(text: &str, jobs: Option<usize>) -> Result<Plan, ExperimentError> {
        let path = Path::new("experiments/arena.toml");
        Plan::new(
            &ExperimentFile::parse(text, path)?,
            path,
            Path::new("out"),
            jobs,
        )
    }

    fn error(text: &str) -> String {
        plan(text, None).unwrap_err().to_string()
    }

    #[test]
    fn the_grid_is_every_variant_at_each_of_its_seeds_over_the_defaults() {
        let plan = plan(FILE, None).unwrap();
        assert_eq!(plan.jobs, 2);
        let runs: Vec<_> = plan
            .runs
            .iter()
            .map(|r| (r.variant.as_str(), r.seed, r.steps, r.threads))
            .collect();
        assert_eq!(
            runs,
            [
                ("room", 0, 300, 1),
                ("room", 1, 300, 1),
                ("room", 2, 300, 1),
                ("quick", 7, 5, 2)
            ]
        );
        assert_eq!(
            plan.runs[0].set,
            ["loss.w_silhouette=100", "loss.w_forward=10"],
            "the defaults' overrides come first"
        );
        assert_eq!(plan.runs[3].preset, "smoke");
        assert_eq!(
            plan.dataset("made").unwrap().path,
            Path::new("out/datasets/made")
        );
        assert_eq!(
            plan.dataset("given").unwrap().path,
            Path::new("experiments/../data/rat"),
            "relative to the experiment file"
        );
        assert_eq!(plan.runs[1].relative_dir(), Path::new("runs/room/seed-1"));
        let line = |args: Vec<OsString>| command_line("bkind3d", &args);
        let run = &plan.runs[1];
        assert_eq!(
            line(run.train_args(
                Path::new("out/datasets/made"),
                Path::new("out/runs/room/seed-1")
            )),
            "bkind3d train --data out/datasets/made --preset cpu-room --set loss.w_silhouette=100 \
             --set loss.w_forward=10 --set train.seed=1 --steps 300 --threads 1 --out \
             out/runs/room/seed-1"
        );
        assert_eq!(
            line(run.resume_args(Path::new("r"))),
            "bkind3d train --resume r --steps 300 --threads 1"
        );
        assert_eq!(
            line(run.evaluate_args(Path::new("d"), Path::new("r"))),
            "bkind3d evaluate --run r --data d --json"
        );
        assert_eq!(
            line(plan.dataset("made").unwrap().synth_args().unwrap()),
            "bkind3d synth --arena 500 --out out/datasets/made"
        );
        assert_eq!(plan.dataset("given").unwrap().synth_args(), None);
        assert_eq!(
            line(plan.dataset("made").unwrap().locate_args().unwrap()),
            "bkind3d locate --data out/datasets/made"
        );
        assert_eq!(
            plan.dataset("given").unwrap().locate_args(),
            None,
            "an existing dataset is not written to"
        );
        assert_eq!(
            command_line("x", &["a b".into(), "it's".into()]),
            r#"x 'a b' 'it'\''s'"#
        );
    }

    #[test]
    fn the_command_line_sets_jobs_and_the_sole_dataset_is_the_default() {
        let text = r#"
            name = "e"
            [defaults]
            steps = 2
            threads = 1
            [[datasets]]
            name = "d"
            synth = []
            [[variants]]
            name = "v"
            preset = "smoke"
        "#;
        let plan = plan(text, Some(3)).unwrap();
        assert_eq!(plan.jobs, 3);
        assert_eq!(plan.runs.len(), 1);
        assert_eq!((plan.runs[0].dataset.as_str(), plan.runs[0].seed), ("d", 0));
    }

    #[test]
    fn a_file_that_leaves_a_setting_open_or_says_one_twice_is_refused() {
        let cases = [
            ("threads = 1\n", "", "no threads"),
            ("steps = 300\n", "", "no steps"),
            ("preset = \"smoke\"\n", "", "variant `quick`: no preset"),
            (
                "seeds = [0, 1, 2]",
                "seeds = [1, 1]",
                "seed 1 is given twice",
            ),
            (
                "dataset = \"given\"",
                "dataset = \"other\"",
                "`other` is not one of",
            ),
            ("[\"loss.w_forward=10\"]", "[\"train.seed=3\"]", "use seeds"),
            ("[\"loss.w_forward=10\"]", "[\"loss\"]", "not KEY=VALUE"),
            (
                "[\"--arena\", \"500\"]",
                "[\"--out\", \"x\"]",
                "must not hold --out",
            ),
            (
                "name = \"quick\"",
                "name = \"room\"",
                "variant `room` is given twice",
            ),
            ("name = \"quick\"", "name = \"../up\"", "names a folder"),
            ("steps = 5", "step = 5", "unknown field `step`"),
            ("path = \"../data/rat\"", "", "exactly one of synth"),
            ("jobs = 2", "jobs = 0", "jobs = 0"),
        ];
        for (from, to, expected) in cases {
            assert!(FILE.contains(from), "{from}");
            let message = error(&FILE.replacen(from, to, 1));
            assert!(
                message.starts_with("experiments/arena.toml") && message.contains(expected),
                "{from} -> {to}: {message}"
            );
        }
        assert!(error("name = \"e\"\n").contains("no [[datasets]]"));
    }
}
