//! Fuzzing the dataset TOML readers on stable Rust: the synthetic skeleton TOML (a mutated
//! skeleton that reads must also build a generator, and render and move without panicking
//! or hanging), a dataset's `config.toml` (layout detection, the `[bkind3d]` scene section)
//! and its `split.toml`. Every input must read or fail with an error naming the file (or
//! the skeleton), never panic. `PROPTEST_CASES` sets the number of inputs (256 by default).

use data::project;
use mutate::{config, mutate, mutation};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;
use synth::skeleton::Skeleton;
use synth::Generator;
use synth::SynthConfig;

/// What `Token` mutations insert: TOML delimiters, keys and extreme values.
const TOKENS: &[&[u8]] = &[
    b"[",
    b"]",
    b"[[",
    b"]]",
    b"{",
    b"}",
    b"=",
    b",",
    b"\"",
    b"\n",
    b"#",
    b".",
    b"-",
    b"0",
    b"0.0",
    b"-1",
    b"1e9",
    b"1e308",
    b"nan",
    b"inf",
    b"-inf",
    b"4294967296",
    b"true",
    b"[[joints]]\n",
    b"parent = ",
    b"name = ",
    b"offset = ",
    b"limits = ",
    b"radius = ",
    b"frames = ",
    b"fps = ",
    b"units = \"m\"\n",
    b"[bkind3d]\n",
    b"cube_side = ",
    b"cam_regex = \"(\"\n",
    b"train = ",
    b"test = ",
    b"\xff",
    b"\0",
];

/// A skeleton (or any generator run) that takes longer than this is a hang.
const LIMIT: Duration = Duration::from_secs(20);

fn skeleton_seed(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("skeletons")
        .join(format!("{name}.toml"));
    std::fs::read(path).unwrap()
}

/// A tiny dataset folder (calibration, frames, config, split) whose `config.toml` and
/// `split.toml` the tests replace; its files' bytes.
fn dataset_seeds() -> &'static (PathBuf, Vec<u8>, Vec<u8>) {
    static SEEDS: std::sync::OnceLock<(PathBuf, Vec<u8>, Vec<u8>)> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        // Under the target folder (statics are never dropped, so a temporary folder would stay).
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("fuzz-dataset-toml-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let root = dir.join("ds");
        let config = SynthConfig {
            sessions: 2,
            frames: Some(2),
            cameras: 2,
            size: [16, 16],
            ..SynthConfig::default()
        };
        synth::generate(&config, &root, false, &|_, _| {}).unwrap();
        let config = std::fs::read(root.join(project::CONFIG)).unwrap();
        let split = std::fs::read(root.join(project::SPLIT)).unwrap();
        (root, config, split)
    })
}

/// Runs `work` on a thread of its own; a run past [`LIMIT`] fails the case as a hang.
fn within_limit<T: Send + 'static>(
    what: String,
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, TestCaseError> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)));
    });
    match receive.recv_timeout(LIMIT) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(_)) => Err(TestCaseError::fail(format!("panicked: {what}"))),
        Err(_) => Err(TestCaseError::fail(format!(
            "hang (over {LIMIT:?}): {what}"
        ))),
    }
}

/// Reads a mutated skeleton; one that reads must build a 2-camera generator whose first
/// session moves and renders.
fn check_skeleton(bytes: Vec<u8>) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fuzzed-skeleton.toml");
    std::fs::write(&path, &bytes).unwrap();
    let name = path.display().to_string();
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let outcome = within_limit(text.clone(), {
        let name = name.clone();
        move || -> Result<(), String> {
            let skeleton = match Skeleton::builtin_or_file(&name) {
                Ok(skeleton) => skeleton,
                Err(error) => return Err(error.to_string()),
            };
            assert!(!skeleton.is_empty());
            let config = SynthConfig {
                skeleton: name.clone(),
                sessions: 2,
                frames: Some(3),
                cameras: 2,
                size: [16, 16],
                ..SynthConfig::default()
            };
            let generator = Generator::new(&config).map_err(|e| e.to_string())?;
            let recording = generator.recording(0);
            for t in 0..3 {
                let views = generator.render_frame(&recording, t);
                assert_eq!(views.len(), 2);
            }
            Ok(())
        }
    })?;
    if let Err(message) = outcome {
        prop_assert!(
            message.contains(&name) || message.contains("invalid setting"),
            "the error does not name the skeleton: {message}"
        );
    }
    Ok(())
}

#[test]
fn the_skeleton_seeds_read() {
    for name in ["rodent", "human"] {
        let text = String::from_utf8(skeleton_seed(name)).unwrap();
        assert_eq!(Skeleton::parse(&text, name).unwrap().name, name);
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_skeletons_read_and_generate_or_fail_naming_the_file(
        seed in 0usize..2,
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let bytes = skeleton_seed(["rodent", "human"][seed]);
        check_skeleton(mutate(&bytes, &mutations, TOKENS))?;
    }

    #[test]
    fn mutated_dataset_configs_and_splits_read_or_fail_naming_the_file(
        which in 0usize..2,
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let (seed_root, config, split) = dataset_seeds();
        // A copy of the dataset's small files, the frames linked, one file mutated.
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("ds");
        std::fs::create_dir_all(root.join("calibration")).unwrap();
        std::fs::copy(
            seed_root.join(project::CALIBRATION),
            root.join(project::CALIBRATION),
        )
        .unwrap();
        std::os::unix::fs::symlink(seed_root.join(project::FRAMES), root.join(project::FRAMES))
            .unwrap();
        let (name, bytes) = [(project::CONFIG, config), (project::SPLIT, split)][which];
        let other = [(project::SPLIT, split), (project::CONFIG, config)][which];
        std::fs::write(root.join(name), mutate(bytes, &mutations, TOKENS)).unwrap();
        std::fs::write(root.join(other.0), other.1).unwrap();
        let file = root.join(name).display().to_string();
        let named = |message: String| -> Result<(), TestCaseError> {
            prop_assert!(message.contains(&file), "the error does not name {file}: {message}");
            Ok(())
        };
        if which == 0 {
            if let Err(error) = data::detect(&root) {
                named(error.to_string())?;
            }
            if let Err(error) = project::read_scene_section(&root) {
                named(error.to_string())?;
            }
        } else if let Err(error) = project::read_split(&root) {
            named(error.to_string())?;
        }
        // Opening the whole dataset must not panic either (its error may name another file).
        let opened = within_limit(file.clone(), {
            let root = root.clone();
            move || data::Dataset::open(&root).map(|_| ()).map_err(|e| e.to_string())
        })?;
        if let Err(message) = opened {
            prop_assert!(message.contains(&root.display().to_string()), "{message}");
        }
    }
}
