//! Checkpoint files: a round trip keeps every tensor and the sidecar, and a damaged tensor
//! file (truncated, or a flipped byte) is refused with an error naming the file.

use model::checkpoint::{self, CheckpointError, Sidecar, TensorFile, FORMAT_VERSION};
use model::loss::forward::ForwardAverages;
use model::loss::LengthAverages;
use preset::Preset;
use std::path::Path;
use tch::{Kind, Tensor};

fn sidecar() -> Sidecar {
    Sidecar {
        format: FORMAT_VERSION,
        step: 42,
        seed: 7,
        optimizer_steps: [42, 41],
        length_averages: LengthAverages {
            values: vec![0.25, 0.5],
            seen: vec![true, false],
        },
        forward_averages: ForwardAverages {
            values: vec![0.5, -0.25],
            seen: true,
        },
        corrected_cameras: Vec::new(),
        preset: Preset::resolve("cpu-small", None, &[]).expect("cpu-small resolves"),
        tensors: TensorFile {
            file: String::new(),
            bytes: 0,
            sha256: String::new(),
        },
    }
}

fn tensors() -> Vec<(String, Tensor)> {
    vec![
        (
            "encoder.stem.weight".to_string(),
            Tensor::arange(24, (Kind::Float, tch::Device::Cpu)).view([2, 3, 4]) / 7.0,
        ),
        (
            "edges.raw".to_string(),
            Tensor::from_slice(&[1.0f32, -0.5, 2.0]),
        ),
    ]
}

fn save(dir: &Path) -> std::path::PathBuf {
    checkpoint::save(dir, "step-000042", &tensors(), sidecar()).expect("save")
}

#[test]
fn round_trip_keeps_tensors_and_state() {
    let dir = tempfile::tempdir().unwrap();
    let path = save(dir.path());
    assert_eq!(path, dir.path().join("step-000042.json"));
    let loaded = checkpoint::load(&path).expect("load");
    assert_eq!(loaded.sidecar.step, 42);
    assert_eq!(loaded.sidecar.optimizer_steps, [42, 41]);
    assert_eq!(loaded.sidecar.length_averages, sidecar().length_averages);
    assert_eq!(loaded.sidecar.forward_averages, sidecar().forward_averages);
    assert_eq!(loaded.sidecar.preset.name, "cpu-small");
    for (name, tensor) in tensors() {
        let got = &loaded.tensors[&name];
        assert!(got.equal(&tensor), "{name} changed in the round trip");
    }
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn a_sidecar_from_before_the_forward_loss_loads_with_no_convention() {
    let dir = tempfile::tempdir().unwrap();
    let path = save(dir.path());
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(json
        .as_object_mut()
        .unwrap()
        .remove("forward_averages")
        .is_some());
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    let loaded = checkpoint::load(&path).expect("load");
    assert!(loaded.sidecar.forward_averages.values.is_empty());
    assert!(!loaded.sidecar.forward_averages.seen);
}

#[test]
fn truncated_tensor_file_is_named_in_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = save(dir.path());
    let tensor_file = dir.path().join("step-000042.safetensors");
    let bytes = std::fs::read(&tensor_file).unwrap();
    std::fs::write(&tensor_file, &bytes[..bytes.len() / 2]).unwrap();
    let error = checkpoint::load(&path)
        .err()
        .expect("a truncated file must be refused");
    assert!(matches!(error, CheckpointError::Corrupt { .. }), "{error}");
    let message = error.to_string();
    assert!(message.contains("step-000042.safetensors"), "{message}");
    assert!(message.contains("truncated"), "{message}");
}

#[test]
fn flipped_byte_fails_the_checksum() {
    let dir = tempfile::tempdir().unwrap();
    let path = save(dir.path());
    let tensor_file = dir.path().join("step-000042.safetensors");
    let mut bytes = std::fs::read(&tensor_file).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x40;
    std::fs::write(&tensor_file, &bytes).unwrap();
    let message = checkpoint::load(&path).err().expect("refused").to_string();
    assert!(message.contains("SHA-256"), "{message}");
}

#[test]
fn latest_marker_points_at_the_newest_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let path = save(dir.path());
    checkpoint::set_latest(dir.path(), &path).unwrap();
    assert_eq!(checkpoint::latest(dir.path()).unwrap(), path);
    let empty = tempfile::tempdir().unwrap();
    let message = checkpoint::latest(empty.path())
        .expect_err("no marker")
        .to_string();
    assert!(message.contains("latest"), "{message}");
}
