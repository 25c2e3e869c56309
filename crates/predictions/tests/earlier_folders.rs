//! A predictions manifest written by an earlier bkind3d still reads, and this one writes the
//! same text for it: `tests/fixtures/manifest.toml` is the manifest of `bkind3d predict --run
//! run-base` at commit 8df4763, on the tiny run that `crates/run/tests/earlier_runs.rs`
//! describes.

use predictions::{Format, Manifest, MANIFEST};

const FIXTURE: &str = include_str!("fixtures/manifest.toml");

#[test]
fn an_earlier_manifest_reads_and_writes_back_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(MANIFEST), FIXTURE).unwrap();
    let manifest = Manifest::read(dir.path()).unwrap();
    assert_eq!(toml::to_string_pretty(&manifest).unwrap(), FIXTURE);
    assert_eq!(
        manifest.weights,
        std::path::Path::new("run-base/final.json")
    );
    assert_eq!((manifest.step, manifest.keypoints), (3, 4));
    assert_eq!(manifest.cameras, ["cam_1", "cam_2", "cam_3"]);
    assert_eq!(manifest.sessions, ["s01-d1", "s02-d1"]);
    assert_eq!(manifest.formats, Format::DEFAULT);
}
