//! Fuzzing the checkpoint sidecar reader (`checkpoint::parse_sidecar`, and `checkpoint::load`
//! of a real checkpoint whose JSON is mutated) on stable Rust: byte mutations of a sidecar
//! as the trainer writes it. Every input must give a sidecar that passes its checks, or an
//! error naming the file; never a panic. `PROPTEST_CASES` sets the number of inputs (256
//! by default).

use model::checkpoint::{self, Sidecar, TensorFile, FORMAT_VERSION};
use model::loss::forward::ForwardAverages;
use model::loss::LengthAverages;
use mutate::{config, mutate, mutation};
use preset::Preset;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use tch::Tensor;

/// What `Token` mutations insert: JSON delimiters, keys and extreme values.
const TOKENS: &[&[u8]] = &[
    b"{",
    b"}",
    b"[",
    b"]",
    b",",
    b":",
    b"\"",
    b"null",
    b"true",
    b"-1",
    b"1e400",
    b"NaN",
    b"18446744073709551616",
    b"\"step\": 1,",
    b"\"format\": 2,",
    b"\"file\": \"../x.safetensors\",",
    b"\"keypoints\": 99,",
    b"\\u0000",
    b"\xff",
    b"0",
];

fn sidecar() -> Sidecar {
    Sidecar {
        format: FORMAT_VERSION,
        step: 42,
        seed: 7,
        optimizer_steps: [42, 41],
        length_averages: LengthAverages {
            values: vec![0.25, 0.5, 0.0],
            seen: vec![true, true, false],
        },
        forward_averages: ForwardAverages {
            values: vec![0.5, -0.25],
            seen: true,
        },
        corrected_cameras: Vec::new(),
        preset: Preset::resolve("smoke", None, &[]).expect("smoke resolves"),
        tensors: TensorFile {
            file: "step-000042.safetensors".into(),
            bytes: 1234,
            sha256: "0123456789abcdef".repeat(4),
        },
    }
}

fn seed() -> &'static [u8] {
    static SEED: OnceLock<Vec<u8>> = OnceLock::new();
    SEED.get_or_init(|| serde_json::to_vec_pretty(&sidecar()).unwrap())
}

/// A real checkpoint (tensor file and sidecar) in a folder of its own.
fn saved() -> &'static (PathBuf, PathBuf) {
    static SAVED: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    SAVED.get_or_init(|| {
        // Under the target folder (statics are never dropped, so a temporary folder would stay).
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("fuzz-checkpoint-json-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let tensors = vec![(
            "edges.raw".to_string(),
            Tensor::from_slice(&[1.0f32, -0.5, 2.0]),
        )];
        let path = checkpoint::save(&dir, "step-000042", &tensors, sidecar()).unwrap();
        (dir, path)
    })
}

fn check_parsed(
    result: Result<Sidecar, checkpoint::CheckpointError>,
    path: &Path,
) -> Result<(), TestCaseError> {
    match result {
        Ok(sidecar) => {
            // What was accepted writes back and reads again.
            let again = serde_json::to_vec(&sidecar).unwrap();
            prop_assert!(checkpoint::parse_sidecar(&again, path).is_ok());
        }
        Err(error) => {
            let message = error.to_string();
            prop_assert!(
                message.contains(&path.display().to_string()),
                "the error does not name the file: {message}"
            );
        }
    }
    Ok(())
}

#[test]
fn the_seed_parses_and_a_saved_checkpoint_loads() {
    let path = Path::new("checkpoints/step-000042.json");
    assert_eq!(checkpoint::parse_sidecar(seed(), path).unwrap().step, 42);
    let (_, saved) = saved();
    assert_eq!(checkpoint::load(saved).unwrap().sidecar.step, 42);
}

#[test]
fn a_sidecar_pointing_outside_its_folder_or_malformed_is_refused() {
    let path = Path::new("run/checkpoints/step-000042.json");
    let refused = |edit: &dyn Fn(&mut Sidecar), expected: &str| {
        let mut bad = sidecar();
        edit(&mut bad);
        let bytes = serde_json::to_vec(&bad).unwrap();
        let error = checkpoint::parse_sidecar(&bytes, path)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("step-000042.json") && error.contains(expected),
            "{error}"
        );
    };
    refused(
        &|s| s.tensors.file = "../../etc/passwd".into(),
        "tensors.file",
    );
    refused(
        &|s| s.tensors.file = "/tmp/x.safetensors".into(),
        "tensors.file",
    );
    refused(&|s| s.tensors.sha256 = "abc".into(), "sha256");
    refused(
        &|s| s.length_averages.seen.pop().map(drop).unwrap_or(()),
        "seen flags",
    );
    refused(&|s| s.optimizer_steps = [43, 0], "optimizer_steps");
    refused(&|s| s.format = 9, "format 9");
    refused(&|s| s.preset.train.steps = 0, "preset");
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_sidecars_parse_or_fail_naming_the_file(
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let path = Path::new("run/checkpoints/step-000042.json");
        let bytes = mutate(seed(), &mutations, TOKENS);
        check_parsed(checkpoint::parse_sidecar(&bytes, path), path)?;
    }

    #[test]
    fn a_checkpoint_with_a_mutated_sidecar_loads_or_fails_naming_a_file(
        mutations in proptest::collection::vec(mutation(), 1..6),
    ) {
        let (dir, saved) = saved();
        let original = std::fs::read(saved).unwrap();
        let path = dir.join("mutated.json");
        std::fs::write(&path, mutate(&original, &mutations, TOKENS)).unwrap();
        match checkpoint::load(&path) {
            Ok(loaded) => prop_assert!(!loaded.tensors.is_empty()),
            Err(error) => {
                let message = error.to_string();
                prop_assert!(
                    message.contains(&dir.display().to_string()),
                    "the error names no file of the checkpoint: {message}"
                );
            }
        }
    }
}
