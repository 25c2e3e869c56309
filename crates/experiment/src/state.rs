//! What each run still needs, decided from its folder and the results file: nothing (its row
//! says it was evaluated), evaluation (its training finished), a resume (it began), or
//! training from the start; what each dataset needs; and the checks that keep an output
//! folder to one experiment (a row or a run folder made with other settings is an error,
//! never silently reused).
//!
//! A run folder is `bkind3d train`'s (see the `model` crate's `RunPaths`: `config.toml`
//! once training began, `final.json` once it finished) with the runner's own
//! `experiment.json` beside it ([`RunRecord`]).

use crate::error::ExperimentError;
use crate::grid::{DatasetPlan, Plan, RunSpec};
use crate::results::{read_rows, Row, Status};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `config.toml` of a run folder: written when training begins.
const RUN_CONFIG: &str = "config.toml";
/// `final.json` of a run folder: written when training finished.
const FINAL_SIDECAR: &str = "final.json";
/// The runner's record in a run folder.
const RUN_RECORD: &str = "experiment.json";

/// What a run needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Nothing: its row says it was trained and evaluated.
    Skip,
    /// Evaluation: its training finished.
    Evaluate,
    /// `train --resume`, then evaluation: its training began.
    Resume,
    /// Training from the start, then evaluation.
    Train,
}

impl Action {
    /// A word for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Action::Skip => "done",
            Action::Evaluate => "evaluate",
            Action::Resume => "resume training",
            Action::Train => "train",
        }
    }
}

/// `experiment.json` of a run folder: the settings the runner started it with, and the wall
/// seconds its training took so far (summed over resumes; a session killed outright is not
/// counted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's settings.
    pub run: RunSpec,
    /// Wall seconds of training so far.
    pub train_seconds: f64,
}

impl RunRecord {
    /// The record's path in the run folder `dir`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(RUN_RECORD)
    }

    /// The record of the run folder `dir`, if it has one.
    pub fn read(dir: &Path) -> Result<Option<RunRecord>, ExperimentError> {
        let path = RunRecord::path(dir);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| ExperimentError::invalid(&path, e.to_string())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(ExperimentError::Read { path, source }),
        }
    }

    /// Writes the record into the run folder `dir`, atomically.
    pub fn write(&self, dir: &Path) -> Result<(), ExperimentError> {
        let path = RunRecord::path(dir);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| ExperimentError::invalid(&path, e.to_string()))?;
        files::write_atomic(&path, text.as_bytes())?;
        Ok(())
    }
}

/// What the run folder `dir` needs, `evaluated` telling whether the results hold the run's
/// row with status ok.
pub fn next_action(dir: &Path, evaluated: bool) -> Action {
    if evaluated {
        Action::Skip
    } else if dir.join(FINAL_SIDECAR).exists() {
        Action::Evaluate
    } else if dir.join(RUN_CONFIG).exists() {
        Action::Resume
    } else {
        Action::Train
    }
}

/// What an output folder holds for a plan, and what its runs and datasets need.
#[derive(Clone, Debug)]
pub struct State {
    /// The rows of the results file (none before the first run ends).
    pub rows: Vec<Row>,
    /// What each run of the plan needs, in its order.
    pub actions: Vec<Action>,
    /// What each dataset of the plan needs, in its order; `None` for one that no run left to
    /// do uses.
    pub datasets: Vec<Option<DatasetAction>>,
}

impl State {
    /// The state of `plan`'s output folder; an error when it belongs to other settings (see
    /// [`plan_actions`]) or an existing dataset is missing.
    pub fn read(plan: &Plan) -> Result<State, ExperimentError> {
        let results = plan.results_path();
        let rows = if results.exists() {
            read_rows(&results)?
        } else {
            Vec::new()
        };
        let actions = plan_actions(plan, &rows)?;
        let datasets =
            plan.datasets
                .iter()
                .map(|dataset| {
                    let needed = plan.runs.iter().zip(&actions).any(|(run, &action)| {
                        run.dataset == dataset.name && action != Action::Skip
                    });
                    needed.then(|| dataset_action(dataset)).transpose()
                })
                .collect::<Result<_, _>>()?;
        Ok(State {
            rows,
            actions,
            datasets,
        })
    }
}

/// What every run of `plan` needs, given the rows of its results file; an error when the
/// results or a run folder belong to other settings than the plan's.
pub fn plan_actions(plan: &Plan, rows: &[Row]) -> Result<Vec<Action>, ExperimentError> {
    let results = plan.results_path();
    if let Some(other) = rows.iter().find(|r| r.experiment != plan.name) {
        return Err(ExperimentError::invalid(
            &results,
            format!(
                "holds results of experiment `{}`, not `{}`: give another --out",
                other.experiment, plan.name
            ),
        ));
    }
    plan.runs
        .iter()
        .map(|run| {
            let dir = plan.out.join(run.relative_dir());
            let row = rows.iter().find(|r| r.is_of(run));
            if let Some(row) = row.filter(|r| r.status == Status::Ok) {
                check_same(&row.run, run, &results, &dir)?;
            }
            match RunRecord::read(&dir)? {
                Some(record) => check_same(&record.run, run, &RunRecord::path(&dir), &dir)?,
                None if dir.join(RUN_CONFIG).exists() => {
                    return Err(ExperimentError::invalid(
                        &dir,
                        format!(
                            "holds a run that this experiment did not start (no {RUN_RECORD}): \
                             move it away or give another --out"
                        ),
                    ))
                }
                None => {}
            }
            let evaluated = row.is_some_and(|r| r.status == Status::Ok);
            Ok(next_action(&dir, evaluated))
        })
        .collect()
}

/// An error unless `recorded` (what `path` says a run was made with) is `planned`.
fn check_same(
    recorded: &RunSpec,
    planned: &RunSpec,
    path: &Path,
    dir: &Path,
) -> Result<(), ExperimentError> {
    if recorded == planned {
        return Ok(());
    }
    Err(ExperimentError::invalid(
        path,
        format!(
            "{} was run with {}, but the experiment file now says {}: give the variant another \
             name, or another --out, or remove {} and its row",
            planned.label(),
            settings(recorded),
            settings(planned),
            dir.display()
        ),
    ))
}

/// A run's settings in a few words.
fn settings(run: &RunSpec) -> String {
    format!(
        "dataset {}, preset {}, set [{}], {} steps, {} threads",
        run.dataset,
        run.preset,
        run.set.join(", "),
        run.steps,
        run.threads
    )
}

/// What a dataset needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DatasetAction {
    /// Nothing: it is an existing folder, or was made by an earlier run of the experiment.
    Ready,
    /// `bkind3d synth`.
    Make,
}

/// The record beside a made dataset: the synth arguments it was made with.
pub fn synth_record_path(dataset: &DatasetPlan) -> PathBuf {
    let mut name = dataset.path.as_os_str().to_owned();
    name.push(".synth.json");
    PathBuf::from(name)
}

/// What `dataset` needs; an error when an existing dataset is missing or a made one was made
/// with other arguments.
pub fn dataset_action(dataset: &DatasetPlan) -> Result<DatasetAction, ExperimentError> {
    let Some(args) = &dataset.synth else {
        if dataset.path.is_dir() {
            return Ok(DatasetAction::Ready);
        }
        return Err(ExperimentError::invalid(
            &dataset.path,
            format!("dataset `{}`: no such folder", dataset.name),
        ));
    };
    if !dataset.path.exists() {
        return Ok(DatasetAction::Make);
    }
    let record = synth_record_path(dataset);
    if let Ok(text) = std::fs::read_to_string(&record) {
        let made: Vec<String> = serde_json::from_str(&text)
            .map_err(|e| ExperimentError::invalid(&record, e.to_string()))?;
        if &made != args {
            return Err(ExperimentError::invalid(
                &record,
                format!(
                    "dataset `{}` was made with synth {:?}, the experiment file now says {:?}: \
                     give it another name or another --out",
                    dataset.name, made, args
                ),
            ));
        }
    }
    Ok(DatasetAction::Ready)
}

/// Writes the record of the synth arguments beside the made `dataset`.
pub fn write_synth_record(dataset: &DatasetPlan) -> Result<(), ExperimentError> {
    let record = synth_record_path(dataset);
    let text = serde_json::to_string(&dataset.synth)
        .map_err(|e| ExperimentError::invalid(&record, e.to_string()))?;
    files::write_atomic(&record, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::ExperimentFile;

    const FILE: &str = r#"
        name = "e"
        [defaults]
        steps = 2
        threads = 1
        seeds = [0, 1]
        [[datasets]]
        name = "d"
        synth = ["--frames", "6"]
        [[variants]]
        name = "a"
        preset = "smoke"
    "#;

    fn plan(out: &Path) -> Plan {
        let path = Path::new("e.toml");
        Plan::new(&ExperimentFile::parse(FILE, path).unwrap(), path, out, None).unwrap()
    }

    fn ok_row(run: &RunSpec) -> Row {
        Row {
            experiment: "e".into(),
            run: run.clone(),
            status: Status::Ok,
            error: None,
            log: None,
            train_seconds: None,
            evaluate_seconds: None,
            device: None,
            commit: None,
            metrics: None,
            evaluation: None,
        }
    }

    /// A run folder as the runner leaves it at each stage.
    fn stage(plan: &Plan, run: &RunSpec, files: &[&str]) {
        let dir = plan.out.join(run.relative_dir());
        std::fs::create_dir_all(&dir).unwrap();
        RunRecord {
            run: run.clone(),
            train_seconds: 1.0,
        }
        .write(&dir)
        .unwrap();
        for file in files {
            std::fs::write(dir.join(file), "").unwrap();
        }
    }

    #[test]
    fn each_run_goes_on_from_where_its_folder_stopped() {
        let dir = tempfile::tempdir().unwrap();
        let plan = plan(dir.path());
        let [first, second] = [&plan.runs[0], &plan.runs[1]];
        assert_eq!(
            plan_actions(&plan, &[]).unwrap(),
            [Action::Train, Action::Train]
        );
        // Killed before training wrote its config: train again.
        stage(&plan, first, &[]);
        assert_eq!(plan_actions(&plan, &[]).unwrap()[0], Action::Train);
        stage(&plan, first, &[RUN_CONFIG]);
        stage(&plan, second, &[RUN_CONFIG, FINAL_SIDECAR]);
        assert_eq!(
            plan_actions(&plan, &[]).unwrap(),
            [Action::Resume, Action::Evaluate]
        );
        // A failed row does not count as done; an ok one does.
        let mut failed = ok_row(second);
        failed.status = Status::Failed;
        assert_eq!(
            plan_actions(&plan, &[failed]).unwrap(),
            [Action::Resume, Action::Evaluate]
        );
        assert_eq!(
            plan_actions(&plan, &[ok_row(second)]).unwrap(),
            [Action::Resume, Action::Skip]
        );
    }

    #[test]
    fn results_or_run_folders_of_other_settings_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let plan = plan(dir.path());
        let mut other = ok_row(&plan.runs[0]);
        other.run.steps = 3;
        let error = plan_actions(&plan, &[other]).unwrap_err().to_string();
        assert!(
            error.contains("results.jsonl") && error.contains("a seed 0 was run with"),
            "{error}"
        );
        let mut renamed = ok_row(&plan.runs[0]);
        renamed.experiment = "f".into();
        let error = plan_actions(&plan, &[renamed]).unwrap_err().to_string();
        assert!(error.contains("experiment `f`"), "{error}");
        let mut changed = plan.runs[1].clone();
        changed.set = vec!["loss.w_forward=1".into()];
        stage(&plan, &changed, &[RUN_CONFIG]);
        let error = plan_actions(&plan, &[]).unwrap_err().to_string();
        assert!(
            error.contains("experiment.json") && error.contains("loss.w_forward=1"),
            "{error}"
        );
        // A run folder the experiment did not start.
        let dir = plan.out.join(plan.runs[1].relative_dir());
        std::fs::remove_file(dir.join(RUN_RECORD)).unwrap();
        let error = plan_actions(&plan, &[]).unwrap_err().to_string();
        assert!(error.contains("did not start"), "{error}");
    }

    #[test]
    fn a_made_dataset_is_reused_only_with_its_own_arguments() {
        let dir = tempfile::tempdir().unwrap();
        let plan = plan(dir.path());
        let dataset = &plan.datasets[0];
        assert_eq!(dataset_action(dataset).unwrap(), DatasetAction::Make);
        std::fs::create_dir_all(&dataset.path).unwrap();
        // Made, but killed before the record was written: reused.
        assert_eq!(dataset_action(dataset).unwrap(), DatasetAction::Ready);
        write_synth_record(dataset).unwrap();
        assert_eq!(dataset_action(dataset).unwrap(), DatasetAction::Ready);
        let mut other = dataset.clone();
        other.synth = Some(vec!["--frames".into(), "7".into()]);
        let error = dataset_action(&other).unwrap_err().to_string();
        assert!(error.contains("was made with synth"), "{error}");
        let missing = DatasetPlan {
            name: "m".into(),
            synth: None,
            path: dir.path().join("nowhere"),
            locate: false,
        };
        assert!(dataset_action(&missing)
            .unwrap_err()
            .to_string()
            .contains("no such folder"));
    }
}
