//! A failed start leaves nothing, or a run that a corrected `train` starts again: a dataset too
//! short for a training pair leaves no folder; a run whose loss blew up before its first
//! checkpoint is replaced by `train --out` with a sane learning rate (it once answered
//! "already holds a run; resume it", while `--resume` failed again with the saved options).

mod common;

use std::process::Output;

fn said(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn a_failed_start_leaves_nothing_or_a_run_that_starts_again() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).display().to_string();
    for (name, count) in [("short", "3"), ("data", "24")] {
        common::succeed(&common::small_synth(&at(name), count), dir.path());
    }
    let train = |data: &str, out: &str, extra: &[&str]| {
        let mut arguments = vec![
            "train", "--data", data, "--preset", "smoke", "--steps", "2", "--out", out, "--device",
            "cpu",
        ];
        arguments.extend(extra);
        common::bkind3d(&arguments, dir.path())
    };
    let short = train(&at("short"), &at("never"), &[]);
    assert!(!short.status.success());
    assert!(
        said(&short).contains("no training pair"),
        "{}",
        said(&short)
    );
    assert!(
        !dir.path().join("never").exists(),
        "a failed start left a folder"
    );

    let blown = train(
        &at("data"),
        &at("run"),
        &["--set", "train.optimizer.lr=1e30"],
    );
    assert!(!blown.status.success());
    let text = said(&blown);
    assert!(
        text.contains("saved no checkpoint") && text.contains("train --out"),
        "{text}"
    );
    let corrected = train(&at("data"), &at("run"), &[]);
    assert!(corrected.status.success(), "{}", said(&corrected));
    let metrics = std::fs::read_to_string(dir.path().join("run/metrics.jsonl")).unwrap();
    assert_eq!(
        metrics.lines().count(),
        2,
        "only the corrected run's steps: {metrics}"
    );
    // A run with training done is never replaced.
    let again = train(&at("data"), &at("run"), &[]);
    assert!(
        said(&again).contains("already holds a run"),
        "{}",
        said(&again)
    );
}
