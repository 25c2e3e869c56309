//! Signals during the long commands, sent to the real binary once it is at work: a single
//! SIGINT, a double SIGINT (0.1 s apart) and a SIGTERM during `train`, `synth`, `predict`,
//! `locate` and `report --video` (whose ffmpeg must not outlive it).
//! Each must leave either the complete output or none under the final name (never a
//! half-written file; an existing output untouched), end with the stated status (130, never a
//! crash), and leave a run that resumes and finishes.

mod common;

use common::s;
use std::collections::BTreeMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Longest a command may take to start working or to stop after a signal.
const LIMIT: Duration = Duration::from_secs(180);

/// How a command is signalled.
#[derive(Clone, Copy, Debug)]
enum Signal {
    /// One SIGINT (Ctrl-C).
    Int,
    /// Two SIGINTs 0.1 s apart (Ctrl-C pressed twice).
    DoubleInt,
    /// One SIGTERM.
    Term,
}

/// The datasets and the run every test uses, made once.
struct Shared {
    _dir: tempfile::TempDir,
    /// 2 sessions x 60 frames, 2 cameras, 32x32: training.
    small: PathBuf,
    /// The same cameras, 2 sessions x 1500 frames: long enough to interrupt prediction.
    long: PathBuf,
    /// A `smoke` run of 2 steps on `small`, with predictions of `long`.
    run: PathBuf,
    frames: PathBuf,
}

fn shared() -> &'static Shared {
    static SHARED: OnceLock<Shared> = OnceLock::new();
    SHARED.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let frames = dir.path().join("frame-store");
        let small = dir.path().join("small");
        let long = dir.path().join("long");
        let run = dir.path().join("run");
        let synth = |out: &Path, count: &str| {
            common::ok(&common::small_synth(&s(out), count), &frames, None)
        };
        synth(&small, "60");
        synth(&long, "1500");
        let shared = Shared {
            _dir: dir,
            small,
            long,
            run,
            frames,
        };
        shared.ok(&train_args(&shared.small, &shared.run, 2));
        shared.ok(&strings(&[
            "predict",
            "--run",
            &s(&shared.run),
            "--data",
            &s(&shared.long),
            "--device",
            "cpu",
        ]));
        shared
    })
}

impl Shared {
    fn ok(&self, arguments: &[String]) {
        common::ok(arguments, &self.frames, None);
    }

    /// Starts the binary with its output in `log`.
    fn spawn(&self, arguments: &[String], log: &Path) -> Child {
        common::command(arguments, &self.frames, None)
            .stdout(std::fs::File::create(log.with_extension("out")).unwrap())
            .stderr(std::fs::File::create(log).unwrap())
            .spawn()
            .unwrap()
    }
}

fn strings(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// A `smoke` training of `steps` steps into `out`, checkpointing every 3 steps.
fn train_args(data: &Path, out: &Path, steps: u64) -> Vec<String> {
    common::train_args(data, out, steps, &["--set", "train.checkpoint_every=3"])
}

/// Waits until `ready()` holds (the command is at work); a failure when the command ends or
/// the limit passes first.
fn wait_until_working(child: &mut Child, log: &Path, ready: impl Fn() -> bool) {
    let started = Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "ended ({status}) before it was interrupted: {}",
                std::fs::read_to_string(log).unwrap_or_default()
            );
        }
        assert!(started.elapsed() < LIMIT, "never got to work");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Sends `signal` to `child`, then waits for it to end (a hang fails).
fn interrupt(child: &mut Child, signal: Signal) -> ExitStatus {
    let pid = child.id() as libc::pid_t;
    let send = |number| {
        // SAFETY: kill only sends a signal to the child this test started.
        unsafe { libc::kill(pid, number) };
    };
    match signal {
        Signal::Int => send(libc::SIGINT),
        Signal::DoubleInt => {
            send(libc::SIGINT);
            std::thread::sleep(Duration::from_millis(100));
            send(libc::SIGINT);
        }
        Signal::Term => send(libc::SIGTERM),
    }
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if started.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("{signal:?}: still running {LIMIT:?} after the signal (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Never a crash: no panic's 101, no abort (134), no segmentation fault (139, SIGSEGV).
fn assert_no_crash(status: ExitStatus, log: &Path) {
    use std::os::unix::process::ExitStatusExt;
    let text = std::fs::read_to_string(log).unwrap_or_default();
    assert!(
        !matches!(status.code(), Some(101 | 134 | 139))
            && !matches!(
                status.signal(),
                Some(libc::SIGSEGV | libc::SIGABRT | libc::SIGBUS)
            ),
        "crashed ({status}): {text}"
    );
    assert!(!text.contains("panicked"), "panicked: {text}");
}

/// Every file under `dir`, relative path -> hash of its bytes.
fn hash_tree(dir: &Path) -> BTreeMap<PathBuf, u64> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, u64>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let mut hasher = DefaultHasher::new();
                std::fs::read(&path).unwrap_or_default().hash(&mut hasher);
                out.insert(
                    path.strip_prefix(root).unwrap().to_path_buf(),
                    hasher.finish(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Names under `dir` (recursively) of temporaries and staging folders.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.contains(".bkind3d-unfinished")
            || name.contains(".bkind3d-previous")
            || name.contains(".bkind3d-lock")
        {
            found.push(path.clone());
        }
        if path.is_dir() {
            found.extend(temporaries(&path));
        }
    }
    found
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &to.join(entry.file_name()));
        } else {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// Every metrics line and sidecar of a run reads; `final.json` exists when `finished`.
fn assert_run_readable(run: &Path) {
    let metrics = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap_or_default();
    for (i, line) in metrics.lines().enumerate() {
        serde_json::from_str::<serde_json::Value>(line)
            .unwrap_or_else(|e| panic!("metrics.jsonl line {}: {e}: {line}", i + 1));
    }
    for entry in std::fs::read_dir(run.join("checkpoints"))
        .unwrap()
        .flatten()
    {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".json") && !name.starts_with('.') {
            let text = std::fs::read_to_string(entry.path()).unwrap();
            serde_json::from_str::<serde_json::Value>(&text)
                .unwrap_or_else(|e| panic!("{name} is half-written: {e}"));
        }
    }
}

/// `train`, interrupted once at work: status 130 (or, for a double Ctrl-C, 130 from the
/// second signal), a run that reads, and a resume that finishes it.
fn train_interrupted(signal: Signal) {
    let shared = shared();
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let log = dir.path().join("train.log");
    // Long enough to be stopped at work, short enough that its checkpoints (one every 3
    // steps, 0.5 MiB each) fit the free-space check on a machine with 1 GiB free.
    let mut child = shared.spawn(&train_args(&shared.small, &run, 1_500), &log);
    let metrics = run.join("metrics.jsonl");
    wait_until_working(&mut child, &log, || {
        std::fs::read_to_string(&metrics).is_ok_and(|t| t.lines().count() >= 5)
    });
    let status = interrupt(&mut child, signal);
    assert_no_crash(status, &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(130), "{signal:?}: {status}: {text}");
    if !matches!(signal, Signal::DoubleInt) {
        assert!(text.contains("checkpoint saved"), "{text}");
        assert!(
            temporaries(&run).is_empty(),
            "temporaries left: {:?}",
            temporaries(&run)
        );
    }
    assert!(
        !run.join("final.json").exists(),
        "a stopped run has no final weights"
    );
    assert_run_readable(&run);
    // The run resumes and finishes a few steps later.
    let done = std::fs::read_to_string(&metrics).unwrap().lines().count() as u64;
    let total = (done + 3).to_string();
    shared.ok(&strings(&[
        "train",
        "--resume",
        &s(&run),
        "--steps",
        &total,
        "--device",
        "cpu",
    ]));
    assert!(run.join("final.json").exists());
    assert_run_readable(&run);
    assert!(
        temporaries(&run).is_empty(),
        "temporaries left after the resume: {:?}",
        temporaries(&run)
    );
}

#[test]
fn ctrl_c_during_train_saves_a_checkpoint_exits_130_and_resumes() {
    train_interrupted(Signal::Int);
}

#[test]
fn a_double_ctrl_c_during_train_exits_130_without_a_crash_and_resumes() {
    // The double Ctrl-C ended in SIGSEGV in 3 of 4 tries before; try it three times.
    for _ in 0..3 {
        train_interrupted(Signal::DoubleInt);
    }
}

#[test]
fn sigterm_during_train_saves_a_checkpoint_exits_130_and_resumes() {
    train_interrupted(Signal::Term);
}

/// `synth --force` over an existing dataset, interrupted once at work: the old dataset is
/// untouched and nothing else is left (after a double Ctrl-C, only a hidden staging folder
/// that the next run clears).
fn synth_interrupted(signal: Signal) {
    let shared = shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    copy_dir(&shared.small, &out);
    let before = hash_tree(&out);
    let log = dir.path().join("synth.log");
    let mut child = shared.spawn(
        &strings(&[
            "synth",
            "--sessions",
            "3",
            "--frames",
            "3000",
            "--cameras",
            "3",
            "--size",
            "64x64",
            "--force",
            "--output",
            "png",
            "--clean",
            "--out",
            &s(&out),
        ]),
        &log,
    );
    wait_until_working(&mut child, &log, || {
        temporaries(dir.path())
            .iter()
            .any(|staging| staging.join("ground-truth/s01-d1.csv").exists())
    });
    let status = interrupt(&mut child, signal);
    assert_no_crash(status, &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(130), "{signal:?}: {status}: {text}");
    assert_eq!(hash_tree(&out), before, "the existing dataset changed");
    let left = temporaries(dir.path());
    match signal {
        Signal::DoubleInt => {
            // Killed at once: at most the hidden staging folder, which the next run removes.
            shared.ok(&strings(&[
                "synth",
                "--sessions",
                "2",
                "--frames",
                "2",
                "--size",
                "16x16",
                "--output",
                "png",
                "--clean",
                "--out",
                &s(&dir.path().join("next")),
            ]));
            assert!(
                temporaries(dir.path()).is_empty(),
                "{:?}",
                temporaries(dir.path())
            );
        }
        _ => assert!(left.is_empty(), "left behind: {left:?}"),
    }
}

#[test]
fn ctrl_c_during_synth_writes_nothing_and_exits_130() {
    synth_interrupted(Signal::Int);
}

#[test]
fn a_double_ctrl_c_during_synth_writes_nothing() {
    synth_interrupted(Signal::DoubleInt);
}

#[test]
fn sigterm_during_synth_writes_nothing_and_exits_130() {
    synth_interrupted(Signal::Term);
}

/// `predict` over a run's existing predictions, interrupted once at work: a non-zero end,
/// the old predictions whole, and the next predict writing a complete new folder.
fn predict_interrupted(signal: Signal) {
    let shared = shared();
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    copy_dir(&shared.run, &run);
    let predictions = run.join("predictions");
    let before = hash_tree(&predictions);
    assert!(before.contains_key(Path::new("manifest.toml")));
    let log = dir.path().join("predict.log");
    let data = s(&shared.long);
    let arguments = strings(&[
        "predict",
        "--run",
        &s(&run),
        "--data",
        &data,
        "--device",
        "cpu",
    ]);
    let mut child = shared.spawn(&arguments, &log);
    // predict catches the signal itself: inherited, SIGINT can arrive ignored (a background
    // job of a non-interactive shell), which once let an interrupted predict finish with 0.
    wait_until_working(&mut child, &log, || {
        std::fs::read_to_string(&log).is_ok_and(|t| t.contains("predicting with"))
    });
    let status = interrupt(&mut child, signal);
    assert_no_crash(status, &log);
    assert_eq!(
        status.code(),
        Some(130),
        "{signal:?}: an interrupted predict ended with {status}: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    assert_eq!(
        hash_tree(&predictions),
        before,
        "the old predictions changed"
    );
    // The next predict replaces them whole (and clears what the killed one left).
    shared.ok(&arguments);
    let after = hash_tree(&predictions);
    assert!(after.contains_key(Path::new("manifest.toml")));
    assert_eq!(after.len(), before.len());
    assert!(temporaries(&run).is_empty(), "{:?}", temporaries(&run));
}

#[test]
fn ctrl_c_during_predict_keeps_the_old_predictions_whole() {
    predict_interrupted(Signal::Int);
}

#[test]
fn a_double_ctrl_c_during_predict_keeps_the_old_predictions_whole() {
    predict_interrupted(Signal::DoubleInt);
}

#[test]
fn sigterm_during_predict_keeps_the_old_predictions_whole() {
    predict_interrupted(Signal::Term);
}

/// The processes (other than this test) whose command line contains `needle`.
fn processes_with(needle: &str) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        if cmdline.contains(needle) && !cmdline.contains("signals-") {
            found.push(cmdline);
        }
    }
    found
}

/// `locate` over a dataset's existing tracks, interrupted at work: status 130, the old tracks
/// byte for byte, and what is left (after a double Ctrl-C: the staging folder only) cleared
/// by the next run.
fn locate_interrupted(signal: Signal) {
    let shared = shared();
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("long");
    copy_dir(&shared.long, &data);
    let tracks = data.join("bkind3d-locate");
    std::fs::create_dir_all(&tracks).unwrap();
    std::fs::write(tracks.join("old.csv"), "an old track").unwrap();
    std::fs::write(
        tracks.join(".bkind3d-output"),
        "command = locate\nfile = old.csv\n",
    )
    .unwrap();
    let before = hash_tree(&tracks);
    let log = dir.path().join("locate.log");
    let mut child = shared.spawn(&strings(&["locate", "--data", &s(&data)]), &log);
    wait_until_working(&mut child, &log, || {
        temporaries(&data)
            .iter()
            .any(|p| p.to_string_lossy().contains("unfinished"))
    });
    std::thread::sleep(Duration::from_millis(300));
    let status = interrupt(&mut child, signal);
    assert_no_crash(status, &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(130), "{signal:?}: {status}: {text}");
    assert_eq!(hash_tree(&tracks), before, "the old tracks changed");
    if !matches!(signal, Signal::DoubleInt) {
        assert!(text.contains("no tracks written"), "{text}");
        assert!(temporaries(&data).is_empty(), "{:?}", temporaries(&data));
    }
}

#[test]
fn ctrl_c_during_locate_keeps_the_old_tracks_whole() {
    locate_interrupted(Signal::Int);
}

#[test]
fn a_double_ctrl_c_during_locate_keeps_the_old_tracks_whole() {
    locate_interrupted(Signal::DoubleInt);
}

#[test]
fn sigterm_during_locate_keeps_the_old_tracks_whole() {
    locate_interrupted(Signal::Term);
}

/// `report --video` interrupted while ffmpeg encodes: status 130, no report, and no ffmpeg
/// left writing after bkind3d ended (it once went on writing a temporary).
fn report_interrupted(signal: Signal) {
    if !Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        eprintln!("skipped: no ffmpeg");
        return;
    }
    let shared = shared();
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    copy_dir(&shared.run, &run);
    let log = dir.path().join("report.log");
    let arguments = strings(&[
        "report",
        "--run",
        &s(&run),
        "--data",
        &s(&shared.long),
        "--video",
        "--frames",
        "0",
    ]);
    let mut child = shared.spawn(&arguments, &log);
    // The encoder writes a temporary named after the report and this bkind3d's process.
    let temporary = format!("report.overlay.mp4.{}.", child.id());
    let encoding = || !processes_with(&temporary).is_empty();
    wait_until_working(&mut child, &log, encoding);
    let status = interrupt(&mut child, signal);
    assert_no_crash(status, &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(130), "{signal:?}: {status}: {text}");
    assert!(!run.join("report").exists(), "a report was written: {text}");
    std::thread::sleep(Duration::from_millis(500));
    assert!(!encoding(), "an ffmpeg outlived bkind3d");
    if !matches!(signal, Signal::DoubleInt) {
        assert!(text.contains("no report written"), "{text}");
        assert!(temporaries(&run).is_empty(), "{:?}", temporaries(&run));
    }
}

#[test]
fn ctrl_c_during_report_video_leaves_no_report_and_no_ffmpeg() {
    report_interrupted(Signal::Int);
}

#[test]
fn a_double_ctrl_c_during_report_video_leaves_no_ffmpeg() {
    report_interrupted(Signal::DoubleInt);
}

#[test]
fn sigterm_during_report_video_leaves_no_report_and_no_ffmpeg() {
    report_interrupted(Signal::Term);
}
