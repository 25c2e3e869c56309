//! `bkind3d experiment` run as a user would: a grid of two variants x two seeds on the
//! `smoke` network and a tiny synthetic dataset, two runs at a time; a runner stopped by
//! SIGTERM while a run trains, then run again (finished runs untouched, the stopped one
//! resumed); a failed run among good ones; and a bad experiment file.

mod common;

use common::{bkind3d, fail, succeed};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The tiny dataset every experiment here makes: 2 sessions (train, test) of 12 frames.
const DATASET: &str = r#"
[[datasets]]
name = "tiny"
synth = ["--sessions", "2", "--frames", "12", "--cameras", "2", "--size", "32x32"]
"#;

/// Writes `experiment.toml` (the given text and [`DATASET`]) into `dir`.
fn experiment_file(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("experiment.toml");
    std::fs::write(&path, format!("{text}\n{DATASET}")).unwrap();
    path
}

fn rows(out: &Path) -> Vec<Value> {
    std::fs::read_to_string(out.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(|line| serde_json::from_str(line).unwrap())
        .collect()
}

/// The model's test metrics of a row.
fn model_metrics(row: &Value) -> &Value {
    row["metrics"]["test"]["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "model")
        .map(|m| &m["errors"])
        .unwrap()
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn a_grid_of_two_variants_and_two_seeds_runs_two_at_a_time_into_results_and_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = experiment_file(
        dir.path(),
        r#"
        name = "grid"
        [defaults]
        preset = "smoke"
        steps = 2
        threads = 1
        seeds = [0, 1]
        [[variants]]
        name = "paper"
        [[variants]]
        name = "forward"
        set = ["loss.w_forward=10"]
        "#,
    );
    let out = dir.path().join("out");
    let output = bkind3d(
        &["experiment", s(&file), "--out", s(&out), "--jobs", "2"],
        dir.path(),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    // Two at a time: the second run starts before the first ends.
    let events: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("started") || l.starts_with("finished"))
        .collect();
    assert_eq!(events.len(), 8, "{stderr}");
    assert!(
        events[0].starts_with("started") && events[1].starts_with("started"),
        "{stderr}"
    );
    assert!(
        stderr.contains("finished paper seed 0 in ") && stderr.contains(": test MPJPE-ms "),
        "{stderr}"
    );
    let rows = rows(&out);
    let keys: Vec<(&str, u64)> = rows
        .iter()
        .map(|r| (r["variant"].as_str().unwrap(), r["seed"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        keys,
        [("paper", 0), ("paper", 1), ("forward", 0), ("forward", 1)]
    );
    for row in &rows {
        assert_eq!(row["status"], "ok", "{row}");
        assert_eq!(row["experiment"], "grid");
        assert_eq!(
            (row["steps"].as_u64(), row["threads"].as_u64()),
            (Some(2), Some(1))
        );
        for metric in ["mpjpe", "mean_shift_mpjpe", "pmpjpe", "n_mpjpe"] {
            let value = model_metrics(row)[metric].as_f64().unwrap();
            assert!(value.is_finite() && value > 0.0, "{metric}: {value}");
        }
        for seconds in ["train_seconds", "evaluate_seconds"] {
            assert!(row[seconds].as_f64().unwrap() > 0.0, "{seconds}");
        }
        // The whole evaluation is kept, and the metrics are its own.
        let evaluation = &row["evaluation"];
        assert_eq!(
            evaluation["rows"][0]["errors"]["mean"]["pmpjpe"],
            model_metrics(row)["pmpjpe"]
        );
        if let Some(commit) = row.get("commit") {
            let stamp = commit.as_str().unwrap();
            // A checkout with uncommitted changes to tracked files is marked so.
            let commit = stamp.strip_suffix("-dirty").unwrap_or(stamp);
            assert!(
                commit.len() == 40 && commit.chars().all(|c| c.is_ascii_hexdigit()),
                "{stamp}"
            );
        }
        let run = out.join(format!(
            "runs/{}/seed-{}",
            row["variant"].as_str().unwrap(),
            row["seed"]
        ));
        let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
        assert!(config.contains("threads = 1"), "{config}");
        assert!(
            config.contains(&format!("seed = {}", row["seed"])),
            "{config}"
        );
        assert!(run.join("evaluate.log").exists() && run.join("train.log").exists());
    }
    assert_eq!(rows[2]["set"], serde_json::json!(["loss.w_forward=10"]));
    let table = std::fs::read_to_string(out.join("results.md")).unwrap();
    for expected in [
        "## Dataset tiny",
        "| paper | 0, 1 |",
        "| forward | 0, 1 |",
        "| centroid baseline |",
    ] {
        assert!(table.contains(expected), "{expected}:\n{table}");
    }
    // The table is remade from the results file alone.
    let remade = succeed(
        &[
            "experiment",
            "table",
            s(&out.join("results.jsonl")),
            "--out",
            "-",
        ],
        dir.path(),
    );
    assert_eq!(remade, table);
    // Run again: nothing to do, nothing changed.
    let plan = succeed(
        &["experiment", s(&file), "--out", s(&out), "--dry-run"],
        dir.path(),
    );
    assert!(plan.contains("4 runs (4 done)"), "{plan}");
    let before = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    succeed(&["experiment", s(&file), "--out", s(&out)], dir.path());
    assert_eq!(
        std::fs::read_to_string(out.join("results.jsonl")).unwrap(),
        before
    );
}

/// Every file under `dir`, relative path -> bytes.
fn files_under(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.insert(path.strip_prefix(root).unwrap().to_path_buf(), bytes);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn a_runner_stopped_by_sigterm_goes_on_without_retraining_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = experiment_file(
        dir.path(),
        r#"
        name = "resume"
        [defaults]
        preset = "smoke"
        steps = 2
        threads = 1
        seeds = [0, 1]
        [[variants]]
        name = "quick"
        [[variants]]
        name = "slow"
        steps = 30
        seeds = [0]
        "#,
    );
    let out = dir.path().join("out");
    let log = dir.path().join("runner.log");
    let mut runner = Command::new(env!("CARGO_BIN_EXE_bkind3d"))
        .args(["experiment", s(&file), "--out", s(&out)])
        .current_dir(dir.path())
        .env("BKIND3D_FRAME_STORE", dir.path().join("frame-store"))
        .stdin(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    // Stop it once the slow run trains (its first step is logged).
    let slow = out.join("runs/slow/seed-0");
    let started = Instant::now();
    while !std::fs::read_to_string(slow.join("metrics.jsonl")).is_ok_and(|t| !t.is_empty()) {
        assert!(
            runner.try_wait().unwrap().is_none(),
            "ended before it was stopped: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "never trained"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let quick = out.join("runs/quick");
    let finished = files_under(&quick);
    // SAFETY: kill only sends a signal to the runner this test started.
    unsafe { libc::kill(runner.id() as libc::pid_t, libc::SIGTERM) };
    let status = runner.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(130), "{text}");
    assert!(text.contains("stopped slow seed 0"), "{text}");
    let train_log = std::fs::read_to_string(slow.join("train.log")).unwrap();
    assert!(train_log.contains("checkpoint saved"), "{train_log}");
    assert!(slow.join("config.toml").exists() && !slow.join("final.json").exists());
    assert_eq!(rows(&out).len(), 2, "the finished runs only");
    let temporaries: Vec<_> = files_under(&out)
        .into_keys()
        .filter(|p| p.to_string_lossy().contains("bkind3d-tmp"))
        .collect();
    assert!(temporaries.is_empty(), "{temporaries:?}");
    // Again: the stopped run resumes, the finished ones are not touched.
    let stderr = {
        let output = bkind3d(&["experiment", s(&file), "--out", s(&out)], dir.path());
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(output.status.success(), "{stderr}");
        stderr
    };
    assert!(stderr.contains("3 runs (2 done)"), "{stderr}");
    assert!(
        stderr.contains("started slow seed 0 (resume training)"),
        "{stderr}"
    );
    assert!(!stderr.contains("started quick"), "{stderr}");
    assert_eq!(files_under(&quick), finished, "a finished run changed");
    let train_log = std::fs::read_to_string(slow.join("train.log")).unwrap();
    assert!(
        train_log.contains("$ bkind3d train --resume")
            && train_log.contains("as the run recorded")
            && train_log.contains("finished 30 steps"),
        "{train_log}"
    );
    let rows = rows(&out);
    assert_eq!(rows.len(), 3);
    assert!(rows.iter().all(|r| r["status"] == "ok"), "{rows:?}");
    assert_eq!(rows[2]["variant"], "slow");
    assert!(model_metrics(&rows[2])["mean_shift_mpjpe"]
        .as_f64()
        .unwrap()
        .is_finite());
}

#[test]
fn a_failed_run_is_recorded_with_its_log_and_the_others_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let file = experiment_file(
        dir.path(),
        r#"
        name = "failing"
        [defaults]
        steps = 2
        threads = 1
        [[variants]]
        name = "broken"
        preset = "no-such-preset"
        [[variants]]
        name = "good"
        preset = "smoke"
        "#,
    );
    let out = dir.path().join("out");
    let stderr = fail(&["experiment", s(&file), "--out", s(&out)], dir.path());
    assert!(stderr.contains("1 of 2 runs failed"), "{stderr}");
    assert!(
        stderr.contains("failed broken seed 0: training ended with"),
        "{stderr}"
    );
    let rows = rows(&out);
    assert_eq!(
        (rows[0]["variant"].as_str(), rows[0]["status"].as_str()),
        (Some("broken"), Some("failed"))
    );
    assert_eq!(
        (rows[1]["variant"].as_str(), rows[1]["status"].as_str()),
        (Some("good"), Some("ok"))
    );
    let log = rows[0]["log"].as_str().unwrap();
    assert_eq!(log, "runs/broken/seed-0/train.log");
    let text = std::fs::read_to_string(out.join(log)).unwrap();
    assert!(text.contains("no-such-preset"), "{text}");
    let table = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(table.contains("| broken | 0 | failed |"), "{table}");
    assert!(
        table.contains("- broken seed 0: training ended with"),
        "{table}"
    );
}

#[test]
fn a_bad_experiment_file_is_named_with_its_problem() {
    let dir = tempfile::tempdir().unwrap();
    let file = experiment_file(
        dir.path(),
        "name = \"bad\"\n[defaults]\nstep = 2\n[[variants]]\nname = \"v\"\n",
    );
    let stderr = fail(&["experiment", s(&file), "--dry-run"], dir.path());
    assert!(
        stderr.contains("experiment.toml") && stderr.contains("unknown field `step`"),
        "{stderr}"
    );
    let stderr = fail(
        &["experiment", s(&dir.path().join("none.toml"))],
        dir.path(),
    );
    assert!(stderr.contains("none.toml"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
