//! Run folders written by an earlier bkind3d still open, and what this one writes keeps every
//! line it wrote: `tests/fixtures/` holds the `config.toml` and `metrics.jsonl` of a run made by
//! bkind3d 0.1.0 at commit 8df4763 (before this crate existed), with
//!
//! ```text
//! bkind3d synth --sessions 2 --test-sessions 1 --frames 12 --cameras 3 --size 32x32 --seed 3 --out data
//! bkind3d train --data data --preset cpu-small --set model.input_size=32 --set model.head_width=8 \
//!   --set model.heatmap_channels=4 --set model.volume_side=8 --set model.keypoints=4 \
//!   --set 'model.encoder.small.widths=[4, 8, 8, 8]' --set 'model.decoder_widths=[8, 8, 8, 8, 8]' \
//!   --set 'model.v2v.widths=[4, 8]' --set 'loss.perceptual_layers=["relu1_2"]' \
//!   --set 'loss.perceptual_weights=[1.0]' --set train.batch_size=2 --set train.frame_gap.frames=2 \
//!   --set train.constraints_after_epochs=0.5 --set train.steps=3 --set train.checkpoint_every=2 \
//!   --out run-base --device cpu
//! ```

use run::{metrics, RunConfig, RunPaths};

const CONFIG: &str = include_str!("fixtures/config.toml");

/// Whether every line of `earlier` is in `now`, in the same order (options added since may
/// add lines; none written before may change).
fn keeps_every_line(earlier: &str, now: &str) -> bool {
    let mut lines = now.lines();
    earlier.lines().all(|line| lines.any(|l| l == line))
}

#[test]
fn an_earlier_config_reads_and_writes_back_line_for_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(RunPaths::new(dir.path()).config, CONFIG).unwrap();
    let config = RunConfig::read(dir.path()).unwrap();
    let written = config.to_toml().unwrap();
    assert!(keeps_every_line(CONFIG, &written), "{written}");
    assert!(!keeps_every_line(
        CONFIG,
        &written.replace("cube_side", "side")
    ));
    assert_eq!(config.data, std::path::Path::new("/tmp/rc/compat/b/data"));
    assert_eq!(config.preset.name, "cpu-small");
    assert_eq!(config.preset.model.keypoints, 4);
    assert_eq!(config.preset.train.steps, 3);
    let scene = config.scene.as_ref().unwrap();
    assert_eq!(
        (scene.cube_side, scene.cube_centre),
        (1000.0, [0.0, 0.0, 120.0])
    );
    let data = config.dataset(None, None);
    assert_eq!(data.path, config.data);
    assert_eq!(data.scene, config.scene.as_ref());
}

#[test]
fn a_config_from_before_runs_kept_their_scene_reads_without_one() {
    let start = CONFIG.find("[scene]").unwrap();
    let end = CONFIG.find("[preset]").unwrap();
    let older = format!("{}{}", &CONFIG[..start], &CONFIG[end..]);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("config.toml"), older).unwrap();
    let config = RunConfig::read(dir.path()).unwrap();
    assert_eq!(config.scene, None);
    assert_eq!(config.dataset(None, None).scene, None);
}

#[test]
fn a_config_that_is_not_one_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = RunConfig::read(dir.path()).unwrap_err().to_string();
    assert!(
        missing.starts_with("cannot read config file") && missing.contains("config.toml"),
        "{missing}"
    );
    std::fs::write(dir.path().join("config.toml"), "data = 3\n").unwrap();
    let wrong = RunConfig::read(dir.path()).unwrap_err().to_string();
    assert!(
        wrong.starts_with("invalid TOML in") && wrong.contains("config.toml"),
        "{wrong}"
    );
}

#[test]
fn an_earlier_metrics_log_reads_every_step() {
    let log = metrics::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/metrics.jsonl"),
    )
    .unwrap();
    let steps: Vec<u64> = log.iter().map(|m| m.step).collect();
    assert_eq!(steps, [1, 2, 3]);
    assert_eq!(log[0].total, 149.9418182373047);
    let epochs: Vec<f64> = log.iter().map(|m| m.epoch).collect();
    assert_eq!(epochs, [0.0, 0.2, 0.4]);
    assert!(
        log.iter().all(|m| !m.constraints),
        "constraints start after 0.5 epochs"
    );
}
