//! `bkind3d demo --quick` end to end: synthesizes a tiny benchmark, trains with the full
//! demo's losses, predicts, evaluates, and leaves the run, the predictions and the metrics
//! table behind.

use std::process::Command;

#[test]
fn quick_demo_runs_the_whole_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let output = Command::new(env!("CARGO_BIN_EXE_bkind3d"))
        .args(["demo", "--quick", "--device", "cpu", "--out"])
        .arg(&out)
        .arg("--frame-store")
        .arg(dir.path().join("frames"))
        .output()
        .expect("run bkind3d");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "demo failed:\n{stderr}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stderr.contains("s/step"), "no duration estimate:\n{stderr}");
    assert!(
        stdout.contains("centroid baseline"),
        "no metrics table:\n{stdout}"
    );
    assert!(
        std::fs::read_dir(dir.path().join("frames"))
            .unwrap()
            .count()
            == 1,
        "the frame store is not where --frame-store says"
    );
    let run = out.join("run");
    for file in [
        "config.toml",
        "metrics.jsonl",
        "final.json",
        "final.safetensors",
        "checkpoints/latest",
    ] {
        assert!(run.join(file).exists(), "missing {file}");
    }
    let predictions = run.join("predictions");
    assert!(predictions.join("skeleton.toml").exists());
    let sessions: Vec<_> = std::fs::read_dir(&predictions)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "npz"))
        .collect();
    assert_eq!(sessions.len(), 2, "one archive per session");
    assert!(out.join("evaluation.txt").exists());
    assert!(run.join("report/index.html").exists(), "no report");
    let log = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 12);
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("w_silhouette = 100.0"), "{config}");
    assert!(config.contains("w_forward = 10.0"), "{config}");
}
