//! Runs a plan: makes the missing datasets, then trains and evaluates each run that is not
//! done in child processes of the same binary (`jobs` runs at a time, so that one run's
//! failure or thread setting never touches another), records each run's row as it ends and
//! rewrites the results file and the table.
//!
//! Stopping: when the stop flag is raised (the first Ctrl-C or SIGTERM), no run starts and
//! every child gets one SIGTERM: training saves a checkpoint, evaluation writes nothing, and
//! the next invocation goes on from there. The children run in their own process group (a
//! Ctrl-C at the terminal reaches the runner only, which passes it on once: a child that got
//! it twice would stop without its checkpoint) and, on Linux, get SIGTERM should the runner
//! die without passing it on.

use crate::child::{open_log, run_child, ChildEnd};
use crate::error::ExperimentError;
use crate::grid::{command_line, Plan, RunSpec};
use crate::results::{record, write_rows, Row, Status};
use crate::state::{write_synth_record, Action, DatasetAction, RunRecord, State};
use crate::summary::Summary;
use crate::table::markdown;
use std::collections::{BTreeMap, VecDeque};
use std::ffi::OsString;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::Instant;

/// How to run the children.
pub struct RunnerOptions<'a> {
    /// The `bkind3d` binary the children run (the runner's own).
    pub program: PathBuf,
    /// `--device` of training and evaluation (absent: their default).
    pub device: Option<String>,
    /// The git commit of the binary, for the rows.
    pub commit: Option<String>,
    /// Raised to stop (see the module documentation).
    pub stop: &'a AtomicBool,
}

/// What the runner reports as it goes.
#[derive(Debug)]
pub enum Event<'a> {
    /// Before any work: the runs of the plan and those done already.
    Planned {
        /// Runs in the plan.
        runs: usize,
        /// Runs the results say are done.
        done: usize,
    },
    /// A dataset is being made with `command`.
    DatasetStarted {
        /// The dataset's name.
        name: &'a str,
        /// The synth command line.
        command: &'a str,
    },
    /// A dataset was made.
    DatasetFinished {
        /// The dataset's name.
        name: &'a str,
        /// Wall seconds it took.
        seconds: f64,
    },
    /// A dataset could not be made; its runs are recorded as failed.
    DatasetFailed {
        /// The dataset's name.
        name: &'a str,
        /// The log of synth.
        log: &'a Path,
    },
    /// A run started.
    RunStarted {
        /// The run.
        run: &'a RunSpec,
        /// What it needs.
        action: Action,
    },
    /// A run ended with its row (ok or failed), now in the results file.
    RunFinished {
        /// The row.
        row: &'a Row,
    },
    /// A run stopped on the stop flag; it goes on at the next invocation.
    RunStopped {
        /// The run.
        run: &'a RunSpec,
    },
}

/// How the runner ended.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Runs in the plan.
    pub runs: usize,
    /// Runs done before this invocation.
    pub skipped: usize,
    /// Runs trained and evaluated by this invocation.
    pub ok: usize,
    /// Runs that failed in this invocation.
    pub failed: usize,
    /// Whether it stopped on the stop flag (some runs are left to do).
    pub stopped: bool,
}

/// Runs `plan` (see the module documentation). Errors are those of the experiment as a
/// whole (results of another experiment in the folder, a results file that cannot be
/// written); a run's failure is its row's.
pub fn run(
    plan: &Plan,
    options: &RunnerOptions,
    on_event: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, ExperimentError> {
    std::fs::create_dir_all(&plan.out).map_err(|e| files::WriteError::new(&plan.out, e))?;
    let _lock = lock(&plan.out)?;
    files::remove_stale(&plan.out)?;
    let State {
        mut rows,
        actions,
        datasets,
    } = State::read(plan)?;
    let pending: Vec<usize> = (0..plan.runs.len())
        .filter(|&i| actions[i] != Action::Skip)
        .collect();
    let mut outcome = Outcome {
        runs: plan.runs.len(),
        skipped: plan.runs.len() - pending.len(),
        ..Outcome::default()
    };
    on_event(Event::Planned {
        runs: outcome.runs,
        done: outcome.skipped,
    });
    let broken = make_datasets(plan, &datasets, options, on_event)?;
    let mut queue = VecDeque::new();
    for &i in &pending {
        let run = &plan.runs[i];
        match broken.get(&run.dataset) {
            Some(log) if !options.stop.load(Ordering::SeqCst) => {
                let mut row = new_row(plan, run, options);
                row.error = Some(format!("dataset `{}` could not be made", run.dataset));
                row.log = Some(relative(plan, log));
                finish_row(plan, &mut rows, row, &mut outcome, on_event)?;
            }
            _ => queue.push_back(i),
        }
    }
    let queue = Mutex::new(queue);
    let mut first_error = None;
    std::thread::scope(|scope| {
        let (sender, receiver) = mpsc::channel();
        for _ in 0..plan.jobs {
            let sender = sender.clone();
            let queue = &queue;
            let actions = &actions;
            scope.spawn(move || loop {
                if options.stop.load(Ordering::SeqCst) {
                    break;
                }
                let Some(i) = queue.lock().ok().and_then(|mut q| q.pop_front()) else {
                    break;
                };
                let _ = sender.send((i, None));
                let end = execute(plan, &plan.runs[i], actions[i], options);
                let _ = sender.send((i, Some(end)));
            });
        }
        drop(sender);
        for (i, end) in receiver {
            let run = &plan.runs[i];
            match end {
                None => on_event(Event::RunStarted {
                    run,
                    action: actions[i],
                }),
                Some(RunEnd::Stopped) => on_event(Event::RunStopped { run }),
                Some(RunEnd::Row(row)) => {
                    if let Err(error) = finish_row(plan, &mut rows, *row, &mut outcome, on_event) {
                        first_error.get_or_insert(error);
                    }
                }
            }
        }
    });
    if let Some(error) = first_error {
        return Err(error);
    }
    write_table(plan, &rows)?;
    outcome.stopped = options.stop.load(Ordering::SeqCst)
        && outcome.skipped + outcome.ok + outcome.failed < outcome.runs;
    Ok(outcome)
}

/// Name of the lock file in the output folder.
const LOCK_FILE: &str = ".experiment.lock";

/// Locks the output folder `out` for this runner (an advisory `flock` on [`LOCK_FILE`],
/// released when the file is dropped or the process ends): a second runner on the same
/// folder would train the same runs at once.
fn lock(out: &Path) -> Result<File, ExperimentError> {
    let path = out.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| files::WriteError::new(&path, e))?;
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: flock only locks the file this process has open.
        let locked = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
        if !locked {
            return Err(ExperimentError::invalid(
                out,
                format!(
                    "another bkind3d experiment is running in this folder (it holds {LOCK_FILE}): \
                     let it finish, or stop it first"
                ),
            ));
        }
    }
    Ok(file)
}

/// Records `row`, rewrites the results and the table, counts and reports it.
fn finish_row(
    plan: &Plan,
    rows: &mut Vec<Row>,
    row: Row,
    outcome: &mut Outcome,
    on_event: &mut dyn FnMut(Event<'_>),
) -> Result<(), ExperimentError> {
    match row.status {
        Status::Ok => outcome.ok += 1,
        Status::Failed => outcome.failed += 1,
    }
    record(rows, row.clone(), &plan.runs);
    write_rows(&plan.results_path(), rows)?;
    write_table(plan, rows)?;
    on_event(Event::RunFinished { row: &row });
    Ok(())
}

fn write_table(plan: &Plan, rows: &[Row]) -> Result<(), ExperimentError> {
    files::write_atomic(&plan.table_path(), markdown(rows).as_bytes())?;
    Ok(())
}

/// Makes the datasets whose action is [`DatasetAction::Make`], one after another; returns
/// those that failed, with their logs.
fn make_datasets(
    plan: &Plan,
    actions: &[Option<DatasetAction>],
    options: &RunnerOptions,
    on_event: &mut dyn FnMut(Event<'_>),
) -> Result<BTreeMap<String, PathBuf>, ExperimentError> {
    let to_make = plan
        .datasets
        .iter()
        .zip(actions)
        .filter(|(_, action)| **action == Some(DatasetAction::Make))
        .map(|(dataset, _)| dataset);
    let mut broken = BTreeMap::new();
    for dataset in to_make {
        if options.stop.load(Ordering::SeqCst) {
            break;
        }
        let Some(args) = dataset.synth_args() else {
            continue;
        };
        let parent = files::parent_of(&dataset.path);
        std::fs::create_dir_all(parent).map_err(|e| files::WriteError::new(parent, e))?;
        let mut log = dataset.path.as_os_str().to_owned();
        log.push(".log");
        let log = PathBuf::from(log);
        let command = command_line("bkind3d", &args);
        on_event(Event::DatasetStarted {
            name: &dataset.name,
            command: &command,
        });
        let started = Instant::now();
        let mut end = open_log(&log, false, &command).and_then(|(out, err)| {
            run_child(&options.program, &args, None, out, err, options.stop)
        });
        if let (Ok(ChildEnd::Success), Some(locate)) = (&end, dataset.locate_args()) {
            // The localiser's output goes to the same log, after synth's.
            let command = command_line("bkind3d", &locate);
            end = open_log(&log, true, &command).and_then(|(out, err)| {
                run_child(&options.program, &locate, None, out, err, options.stop)
            });
        }
        match end {
            Ok(ChildEnd::Success) => {
                write_synth_record(dataset)?;
                on_event(Event::DatasetFinished {
                    name: &dataset.name,
                    seconds: started.elapsed().as_secs_f64(),
                });
            }
            Ok(ChildEnd::Stopped) => break,
            Ok(ChildEnd::Failed(_)) | Err(_) => {
                on_event(Event::DatasetFailed {
                    name: &dataset.name,
                    log: &log,
                });
                broken.insert(dataset.name.clone(), log);
            }
        }
    }
    Ok(broken)
}

/// How one run's work ended.
enum RunEnd {
    /// With its row.
    Row(Box<Row>),
    /// On the stop flag, to go on later.
    Stopped,
}

/// Why a run failed.
struct Failure {
    message: String,
    /// The log to read, in the run folder.
    log: Option<PathBuf>,
}

impl From<ExperimentError> for Failure {
    fn from(error: ExperimentError) -> Failure {
        Failure {
            message: error.to_string(),
            log: None,
        }
    }
}

/// The row of `run` before it ends: failed, nothing measured.
fn new_row(plan: &Plan, run: &RunSpec, options: &RunnerOptions) -> Row {
    Row {
        experiment: plan.name.clone(),
        run: run.clone(),
        status: Status::Failed,
        error: None,
        log: None,
        train_seconds: None,
        evaluate_seconds: None,
        device: options.device.clone(),
        commit: options.commit.clone(),
        metrics: None,
        evaluation: None,
    }
}

/// Trains (as `action` says) and evaluates `run`.
fn execute(plan: &Plan, run: &RunSpec, action: Action, options: &RunnerOptions) -> RunEnd {
    let mut row = new_row(plan, run, options);
    match train_and_evaluate(plan, run, action, options, &mut row) {
        Ok(true) => {
            row.status = Status::Ok;
            RunEnd::Row(Box::new(row))
        }
        Ok(false) => RunEnd::Stopped,
        Err(failure) => {
            row.error = Some(failure.message);
            row.log = failure.log.map(|log| relative(plan, &log));
            RunEnd::Row(Box::new(row))
        }
    }
}

/// The steps of [`execute`], filling `row`; `Ok(false)` when stopped.
fn train_and_evaluate(
    plan: &Plan,
    run: &RunSpec,
    action: Action,
    options: &RunnerOptions,
    row: &mut Row,
) -> Result<bool, Failure> {
    let dir = plan.out.join(run.relative_dir());
    std::fs::create_dir_all(&dir)
        .map_err(|e| ExperimentError::from(files::WriteError::new(&dir, e)))?;
    // The run folder holds the runner's record and log beside the run: marked as a run of
    // `train` while still empty, so that `train --out` takes it (a folder it cannot take is
    // refused by `train` itself, with the reason).
    let _ = files::output::claim_folder(&dir, "train");
    files::remove_stale(&dir).map_err(ExperimentError::from)?;
    let data = &plan
        .dataset(&run.dataset)
        .ok_or_else(|| Failure {
            message: format!("dataset `{}` is not in the plan", run.dataset),
            log: None,
        })?
        .path;
    let mut record = RunRecord::read(&dir)?.unwrap_or(RunRecord {
        run: run.clone(),
        train_seconds: 0.0,
    });
    record.write(&dir)?;
    let device_args = |mut args: Vec<OsString>| {
        if let Some(device) = &options.device {
            args.extend(["--device".into(), device.into()]);
        }
        args
    };
    if matches!(action, Action::Train | Action::Resume) {
        let args = device_args(match action {
            Action::Train => run.train_args(data, &dir),
            _ => run.resume_args(&dir),
        });
        let log = dir.join("train.log");
        let started = Instant::now();
        let end = child(options, &args, run.threads, &log, true, None);
        record.train_seconds += started.elapsed().as_secs_f64();
        record.write(&dir)?;
        if !finished(end, "training", &log)? {
            return Ok(false);
        }
    }
    row.train_seconds = Some(record.train_seconds);
    if options.stop.load(Ordering::SeqCst) {
        return Ok(false);
    }
    let args = device_args(run.evaluate_args(data, &dir));
    let log = dir.join("evaluate.log");
    let json_path = dir.join("evaluation.json");
    let temporary = files::temporary_path(&json_path);
    let started = Instant::now();
    let end = child(options, &args, run.threads, &log, false, Some(&temporary));
    row.evaluate_seconds = Some(started.elapsed().as_secs_f64());
    let ended = finished(end, "evaluation", &log);
    if !matches!(ended, Ok(true)) {
        let _ = std::fs::remove_file(&temporary);
        return ended;
    }
    let unreadable = |message: String| Failure {
        message: format!("evaluation: {message}"),
        log: Some(log.clone()),
    };
    let text = std::fs::read_to_string(&temporary).map_err(|e| unreadable(e.to_string()))?;
    let evaluation: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| unreadable(format!("its output is not JSON: {e}")))?;
    let summary = Summary::from_evaluation(&evaluation).map_err(|e| {
        unreadable(format!(
            "its JSON is not an evaluation ({e}; a value that is not a number, from a run that \
             diverged, prints as null)"
        ))
    })?;
    files::commit(&temporary, &json_path).map_err(ExperimentError::from)?;
    row.metrics = Some(summary);
    row.evaluation = Some(evaluation);
    Ok(true)
}

/// Runs one child of a run with its log (appended to when `append`) and, when given, its
/// standard output into `stdout` (else into the log).
fn child(
    options: &RunnerOptions,
    args: &[OsString],
    threads: usize,
    log: &Path,
    append: bool,
    stdout: Option<&Path>,
) -> std::io::Result<ChildEnd> {
    let (mut out, err) = open_log(log, append, &command_line("bkind3d", args))?;
    if let Some(path) = stdout {
        out = File::create(path)?;
    }
    run_child(
        &options.program,
        args,
        Some(threads),
        out,
        err,
        options.stop,
    )
}

/// Whether a child `end`ed well (`Ok(true)`) or on the stop flag (`Ok(false)`); a failure
/// naming `what` and its `log` otherwise.
fn finished(end: std::io::Result<ChildEnd>, what: &str, log: &Path) -> Result<bool, Failure> {
    let failure = |message: String| Failure {
        message,
        log: Some(log.to_path_buf()),
    };
    match end {
        Ok(ChildEnd::Success) => Ok(true),
        Ok(ChildEnd::Stopped) => Ok(false),
        Ok(ChildEnd::Failed(status)) => Err(failure(format!("{what} ended with {status}"))),
        Err(error) => Err(failure(format!("{what} could not start: {error}"))),
    }
}

/// `path` relative to the output folder (where it is inside it).
fn relative(plan: &Plan, path: &Path) -> PathBuf {
    path.strip_prefix(&plan.out).unwrap_or(path).to_path_buf()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_runner_at_a_time_holds_an_output_folder() {
        let dir = tempfile::tempdir().unwrap();
        let held = lock(dir.path()).unwrap();
        let error = lock(dir.path()).unwrap_err().to_string();
        assert!(
            error.contains("another bkind3d experiment is running"),
            "{error}"
        );
        drop(held);
        lock(dir.path()).unwrap();
    }
}
