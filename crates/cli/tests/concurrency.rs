//! Two writers on one run or one output folder, started 10 times at pseudo-random offsets
//! through the real binary: `predict` twice into one folder, `train` twice into one new run
//! folder, `train --resume` twice on one run. Each pair must end without a mixed result: the
//! folder whole from one writer (its manifest, marker and files agree), a run whose config,
//! metrics and final weights agree; a writer that does not get its turn refuses with a message
//! saying who holds the run, and none crashes or leaves a temporary behind.

mod common;

use common::{s, train_args};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// How many times each pair is raced.
const RACES: u64 = 10;

struct Shared {
    _dir: tempfile::TempDir,
    dataset: PathBuf,
    run: PathBuf,
    frames: PathBuf,
}

impl Shared {
    fn new() -> Shared {
        let dir = tempfile::tempdir().unwrap();
        let dataset = dir.path().join("dataset");
        let run = dir.path().join("run");
        let frames = dir.path().join("frame-store");
        let shared = Shared {
            dataset,
            run,
            frames,
            _dir: dir,
        };
        let ds = s(&shared.dataset);
        shared.ok(&common::small_synth(&ds, "24"));
        shared.ok(&train_args(&shared.dataset, &shared.run, 2, &[]));
        shared
    }

    fn command(&self, arguments: &[String]) -> Command {
        let mut command = common::command(arguments, &self.frames, None);
        command.stdout(Stdio::piped()).stderr(Stdio::piped());
        command
    }

    fn ok(&self, arguments: &[impl AsRef<std::ffi::OsStr>]) {
        common::ok(arguments, &self.frames, None);
    }

    /// Starts `first`, then `second` after `offset`; both outputs.
    fn race(&self, first: &[String], second: &[String], offset: Duration) -> [Output; 2] {
        let a = self.command(first).spawn().unwrap();
        std::thread::sleep(offset);
        let b = self.command(second).spawn().unwrap();
        [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()]
    }
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// A pseudo-random offset of 0 to 400 ms for race `i` (splitmix64).
fn offset(i: u64) -> Duration {
    let mut z = i.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    Duration::from_millis((z ^ (z >> 31)) % 400)
}

/// Never a crash, never a panic; a refusal says why.
fn assert_clean_end(output: &Output, what: &str) {
    let said = text(output);
    assert!(
        !matches!(output.status.code(), None | Some(101 | 134 | 139)),
        "{what} crashed ({}): {said}",
        output.status
    );
    assert!(!said.contains("panicked"), "{what}: {said}");
    if !output.status.success() {
        assert!(
            said.contains("in use by `bkind3d train` (process")
                || said.contains("already holds a run"),
            "{what} refused without saying why: {said}"
        );
    }
}

/// Names under `dir` (recursively) of unfinished outputs, moved-aside folders and locks.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.contains(".bkind3d-") && name != ".bkind3d-output" {
            found.push(entry.path());
        }
        if entry.path().is_dir() {
            found.extend(leftovers(&entry.path()));
        }
    }
    found
}

/// Files of a folder (recursively, relative), the marker left out.
fn files_in(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            let sub = entry.file_name().to_string_lossy().into_owned();
            out.extend(files_in(&path).into_iter().map(|f| format!("{sub}/{f}")));
        } else if entry.file_name() != ".bkind3d-output" {
            out.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    out.sort();
    out
}

#[test]
fn two_predicts_into_one_folder_never_mix() {
    let shared = Shared::new();
    let out = shared.run.join("predictions");
    let predict = |format: &str| {
        [
            "predict",
            "--run",
            &s(&shared.run),
            "--format",
            format,
            "--device",
            "cpu",
        ]
        .map(String::from)
        .to_vec()
    };
    for i in 0..RACES {
        let outputs = shared.race(&predict("anipose"), &predict("npz"), offset(i));
        for (output, who) in outputs.iter().zip(["first", "second"]) {
            assert!(output.status.success(), "{who} predict: {}", text(output));
        }
        // The folder is one writer's whole: only CSVs or only archives, as its manifest says.
        let files = files_in(&out);
        let manifest = std::fs::read_to_string(out.join("manifest.toml")).unwrap();
        let (own, other) = if manifest.contains("\"anipose\"") {
            (".csv", ".npz")
        } else {
            (".npz", ".csv")
        };
        assert!(
            files.iter().any(|f| f.ends_with(own)) && !files.iter().any(|f| f.ends_with(other)),
            "race {i}: a mixed folder {files:?} for the manifest {manifest}"
        );
        let marker = std::fs::read_to_string(out.join(".bkind3d-output")).unwrap();
        let listed: Vec<String> = marker
            .lines()
            .filter_map(|l| l.strip_prefix("file = ").map(String::from))
            .collect();
        assert_eq!(listed, files, "race {i}: the marker lists other files");
        assert!(
            leftovers(&shared.run).is_empty(),
            "{:?}",
            leftovers(&shared.run)
        );
    }
}

/// A run's metrics and final weights agree (the steps logged and saved), and with its config's
/// planned steps when `planned` is not given (a fresh run; a resume plans anew).
fn assert_run_whole(run: &Path, race: u64, planned: Option<u64>) {
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let in_config: u64 = config
        .lines()
        .find_map(|l| l.trim().strip_prefix("steps = "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("race {race}: no steps in {config}"));
    let planned = planned.unwrap_or(in_config);
    let logged = std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .count() as u64;
    let sidecar = std::fs::read_to_string(run.join("final.json")).unwrap();
    let saved: serde_json::Value = serde_json::from_str(&sidecar).unwrap();
    assert_eq!(
        (logged, saved["step"].as_u64()),
        (planned, Some(planned)),
        "race {race}: config plans {planned} steps, metrics log {logged}, final.json {}",
        saved["step"]
    );
    assert!(
        leftovers(run).is_empty(),
        "race {race}: {:?}",
        leftovers(run)
    );
}

#[test]
fn two_trains_into_one_new_run_never_mix() {
    let shared = Shared::new();
    let root = tempfile::tempdir().unwrap();
    for i in 0..RACES {
        let run = root.path().join(format!("run-{i}"));
        let outputs = shared.race(
            &train_args(&shared.dataset, &run, 3, &[]),
            &train_args(&shared.dataset, &run, 5, &[]),
            offset(i + 100),
        );
        for (output, who) in outputs.iter().zip(["first", "second"]) {
            assert_clean_end(output, who);
        }
        let finished = outputs.iter().filter(|o| o.status.success()).count();
        assert_eq!(
            finished, 1,
            "race {i}: {finished} trainings finished in one folder"
        );
        assert_run_whole(&run, i, None);
    }
}

#[test]
fn two_resumes_of_one_run_never_lose_steps() {
    let shared = Shared::new();
    let root = tempfile::tempdir().unwrap();
    for i in 0..RACES {
        let run = root.path().join(format!("run-{i}"));
        shared.ok(&train_args(&shared.dataset, &run, 2, &[]));
        let resume = |steps: &str| {
            [
                "train",
                "--resume",
                &s(&run),
                "--steps",
                steps,
                "--device",
                "cpu",
            ]
            .map(String::from)
            .to_vec()
        };
        let outputs = shared.race(&resume("6"), &resume("9"), offset(i + 200));
        for (output, who) in outputs.iter().zip(["first", "second"]) {
            assert_clean_end(output, who);
        }
        assert!(
            outputs.iter().any(|o| o.status.success()),
            "race {i}: none resumed"
        );
        // The last resume to end is the one whose total the run reached.
        let reached = if outputs[1].status.success() { 9 } else { 6 };
        assert_run_whole(&run, i, Some(reached));
    }
}

