//! Two writers on one run or one output folder, started 10 times at pseudo-random offsets
//! through the real binary: `predict` twice into one folder, `train` twice into one new run
//! folder, `train --resume` twice on one run, `locate` twice into one dataset's tracks,
//! `report` twice into one folder, `label` twice into one folder. Each pair must end without a
//! mixed result: the folder whole from one writer (its manifest or page, marker and files
//! agree), a run whose config, metrics and final weights agree, every labelled video whole; a
//! writer that does not get its turn waits for it, or refuses with a message saying who holds
//! the run, and none crashes or leaves a temporary behind.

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
    /// The small dataset (2 sessions x 24 frames, 2 cameras, 32x32) and a run of 2 steps on it.
    fn new() -> Shared {
        let shared = Shared::empty();
        let ds = s(&shared.dataset);
        shared.ok(&common::small_synth(&ds, "24"));
        shared.ok(&train_args(&shared.dataset, &shared.run, 2, &[]));
        shared
    }

    /// A folder where the dataset and the run are still to be made.
    fn empty() -> Shared {
        let dir = tempfile::tempdir().unwrap();
        Shared {
            dataset: dir.path().join("dataset"),
            run: dir.path().join("run"),
            frames: dir.path().join("frame-store"),
            _dir: dir,
        }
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

/// The files a folder's marker lists.
fn marker_files(folder: &Path) -> Vec<String> {
    let marker = std::fs::read_to_string(folder.join(".bkind3d-output")).unwrap();
    let mut listed: Vec<String> = marker
        .lines()
        .filter_map(|l| l.strip_prefix("file = ").map(String::from))
        .collect();
    listed.sort();
    listed
}

/// Both writers of a race ended well (the second waited for the first's lock).
fn assert_both_finished(outputs: &[Output; 2], race: u64, what: &str) {
    for (output, who) in outputs.iter().zip(["first", "second"]) {
        assert!(
            output.status.success(),
            "race {race}: {who} {what}: {}",
            text(output)
        );
    }
}

#[test]
fn two_locates_into_one_tracks_folder_never_mix() {
    // 48x48 frames, where the localiser finds the subject (at 32x32 it is too small).
    let shared = Shared::empty();
    let ds = s(&shared.dataset);
    shared.ok(&common::synth_sized(&ds, "24", "48x48"));
    let tracks = shared.dataset.join("bkind3d-locate");
    let locate = |extra: &[&str]| {
        let mut arguments = vec!["locate".to_string(), "--data".into(), s(&shared.dataset)];
        arguments.extend(extra.iter().map(|a| a.to_string()));
        arguments
    };
    let sessions = ["s01-d1", "s02-d1"];
    for i in 0..RACES {
        let outputs = shared.race(&locate(&["--pictures"]), &locate(&[]), offset(i + 300));
        assert_both_finished(&outputs, i, "locate");
        // One writer's folder whole: every session's track, with a picture or with none.
        let files = files_in(&tracks);
        let csvs: Vec<String> = sessions.iter().map(|s| format!("{s}.csv")).collect();
        let with_pictures: Vec<String> = sessions
            .iter()
            .flat_map(|s| [format!("{s}.csv"), format!("{s}.png")])
            .collect();
        assert!(
            files == csvs || files == with_pictures,
            "race {i}: a mixed tracks folder {files:?}"
        );
        assert_eq!(
            marker_files(&tracks),
            files,
            "race {i}: the marker lists other files"
        );
        assert!(
            leftovers(&shared.dataset).is_empty(),
            "race {i}: {:?}",
            leftovers(&shared.dataset)
        );
    }
}

/// The pictures an HTML page shows (its `src="..."`), sorted.
fn shown_on(page: &Path) -> Vec<String> {
    let html = std::fs::read_to_string(page).unwrap();
    let mut shown: Vec<String> = html
        .split("src=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next().map(String::from))
        .collect();
    shown.sort();
    shown.dedup();
    shown
}

#[test]
fn two_reports_into_one_folder_never_mix() {
    let shared = Shared::new();
    shared.ok(&["predict", "--run", &s(&shared.run), "--device", "cpu"]);
    let out = shared.run.join("report");
    let report = |frames: &str| {
        ["report", "--run", &s(&shared.run), "--frames", frames]
            .map(String::from)
            .to_vec()
    };
    for i in 0..RACES {
        let outputs = shared.race(&report("1"), &report("2"), offset(i + 400));
        assert_both_finished(&outputs, i, "report");
        // One writer's page whole: the folder holds the page and exactly what it shows.
        let mut files = files_in(&out);
        files.retain(|f| f != "index.html");
        let shown = shown_on(&out.join("index.html"));
        assert_eq!(files, shown, "race {i}: the folder and its page disagree");
        let mut listed = marker_files(&out);
        listed.retain(|f| f != "index.html");
        assert_eq!(listed, shown, "race {i}: the marker lists other files");
        assert!(
            leftovers(&shared.run).is_empty(),
            "race {i}: {:?}",
            leftovers(&shared.run)
        );
    }
}

#[test]
fn two_labels_into_one_folder_never_leave_a_partial_video() {
    if !data::video::ffmpeg_available() {
        eprintln!("skipped: ffmpeg is not installed");
        return;
    }
    let shared = Shared::new();
    shared.ok(&["predict", "--run", &s(&shared.run), "--device", "cpu"]);
    let out = shared.run.join("videos-labeled");
    // One session, at the frames' own size: the race, not the drawing, is under test.
    let label = |extra: &[&str]| {
        let mut arguments = vec![
            "label".to_string(),
            "--run".into(),
            s(&shared.run),
            "--session".into(),
            "s01-d1".into(),
            "--min-width".into(),
            "0".into(),
        ];
        arguments.extend(extra.iter().map(|a| a.to_string()));
        arguments
    };
    for i in 0..RACES {
        if out.exists() {
            std::fs::remove_dir_all(&out).unwrap();
        }
        let outputs = shared.race(
            &label(&["--cameras", "cam_1"]),
            &label(&[]),
            offset(i + 500),
        );
        assert_both_finished(&outputs, i, "label");
        // Every video whole (all 24 frames): each camera's, written by one writer or both.
        let files = files_in(&out);
        assert_eq!(
            files,
            ["s01-d1/cam_1.mp4", "s01-d1/cam_2.mp4"],
            "race {i}: the videos written"
        );
        for file in &files {
            let frames = data::video::probe(&out.join(file)).unwrap().frame_count();
            assert_eq!(frames, 24, "race {i}: {file} holds {frames} frames");
        }
        assert!(
            leftovers(&shared.run).is_empty(),
            "race {i}: {:?}",
            leftovers(&shared.run)
        );
    }
}
