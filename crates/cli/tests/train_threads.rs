//! `bkind3d train --threads N`: the run records the count in its config.toml, a resume uses
//! the recorded count unless told otherwise (and warns when told another), and a run made
//! before the count was recorded still resumes.

mod common;

use common::{bkind3d, fail, succeed};
use std::path::Path;

fn resume(dir: &Path, steps: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "train", "--resume", "run", "--steps", steps, "--device", "cpu",
    ];
    args.extend(extra);
    let output = bkind3d(&args, dir);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{args:?}: {stderr}");
    stderr
}

#[test]
fn the_thread_count_is_recorded_and_used_again_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    succeed(
        &[
            "synth",
            "--sessions",
            "2",
            "--frames",
            "12",
            "--cameras",
            "2",
            "--size",
            "32x32",
            "--out",
            "ds",
        ],
        dir,
    );
    succeed(
        &[
            "train",
            "--data",
            "ds",
            "--preset",
            "smoke",
            "--steps",
            "2",
            "--threads",
            "2",
            "--out",
            "run",
            "--device",
            "cpu",
        ],
        dir,
    );
    let config = dir.join("run/config.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    assert!(text.contains("\nthreads = 2\n"), "{text}");
    let stderr = resume(dir, "3", &[]);
    assert!(
        stderr.contains("(2 libtorch threads, as the run recorded)"),
        "{stderr}"
    );
    let stderr = resume(dir, "4", &["--threads", "1"]);
    assert!(
        stderr.contains("warning: --threads 1 although the run trained with 2 threads"),
        "{stderr}"
    );
    // The record stays the run's first count.
    assert!(std::fs::read_to_string(&config)
        .unwrap()
        .contains("\nthreads = 2\n"));
    // A run folder from before the count was recorded.
    std::fs::write(&config, text.replace("\nthreads = 2\n", "\n")).unwrap();
    let stderr = resume(dir, "5", &[]);
    assert!(
        stderr.contains("the run recorded no thread count"),
        "{stderr}"
    );
    let stderr = fail(
        &["train", "--data", "ds", "--out", "other", "--threads", "0"],
        dir,
    );
    assert!(stderr.contains("--threads"), "{stderr}");
}
