//! `train --cameras`: a run trained on some of the cameras stores and trains on those views
//! only, records them, predicts from them by default and from any of the dataset's with
//! `predict --cameras`; an unknown camera is refused before anything is written.

mod common;

use common::{fail, s, succeed, synth_of, train_args};
use std::path::Path;

/// `path`'s text without any white space (TOML arrays may be written over several lines).
fn compact(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .replace(char::is_whitespace, "")
}

/// The JSON header of the one frame store file in `dir`.
fn store_header(dir: &Path) -> String {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "frames"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let bytes = std::fs::read(&files[0]).unwrap();
    String::from_utf8_lossy(&bytes[..4096.min(bytes.len())]).into_owned()
}

#[test]
fn a_run_trained_on_some_cameras_uses_those_and_predicts_from_any() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(&synth_of("synth", "12", "3", "48x48"), root);
    let store = root.join("store");
    let extra = ["--cameras", "cam_3,cam_1", "--frame-store", &s(&store)];
    let train = train_args(&root.join("synth"), &root.join("run"), 2, &extra);
    succeed(&train.iter().map(String::as_str).collect::<Vec<_>>(), root);

    let config = compact(&root.join("run/config.toml"));
    assert!(config.contains(r#"cameras=["cam_3","cam_1""#), "{config}");
    let header = store_header(&store);
    assert!(header.contains(r#""views":2"#), "{header}");

    succeed(&["predict", "--run", "run", "--device", "cpu"], root);
    let manifest = compact(&root.join("run/predictions/manifest.toml"));
    assert!(
        manifest.contains(r#"cameras=["cam_1","cam_3""#),
        "{manifest}"
    );

    let other = [
        "predict",
        "--run",
        "run",
        "--device",
        "cpu",
        "--cameras",
        "cam_2,cam_3",
    ];
    succeed(&other, root);
    let manifest = compact(&root.join("run/predictions/manifest.toml"));
    assert!(
        manifest.contains(r#"cameras=["cam_2","cam_3""#),
        "{manifest}"
    );

    let bad = train_args(
        &root.join("synth"),
        &root.join("bad"),
        2,
        &["--cameras", "cam_1,cam_9"],
    );
    let message = fail(&bad.iter().map(String::as_str).collect::<Vec<_>>(), root);
    assert!(
        message.contains("no camera called cam_9 (the cameras: cam_1, cam_2, cam_3)"),
        "{message}"
    );
    assert!(!root.join("bad/config.toml").exists());
}
