//! Checkpoints: the var-store tensors and optimizer buffers in one safetensors file, and a
//! JSON sidecar (step, sampler seed, length averages, optimizer counters, the resolved preset,
//! and the byte length + SHA-256 of the tensor file). Both are written to a temporary file and
//! renamed into place, sidecar last, so a checkpoint whose sidecar exists is complete; the
//! length and checksum catch a tensor file damaged afterwards.

use crate::loss::forward::ForwardAverages;
use crate::loss::LengthAverages;
use preset::Preset;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use tch::Tensor;

/// Version of the sidecar layout.
pub const FORMAT_VERSION: u32 = 1;

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A checkpoint file or folder could not be read or created.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A sidecar that is not JSON of the sidecar layout, or could not be written as JSON.
    #[error("{path}: invalid checkpoint sidecar: {source}")]
    SidecarJson {
        /// The sidecar.
        path: PathBuf,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// A sidecar whose content does not fit (another format version, optimizer state or
    /// length averages for another network).
    #[error("{path}: invalid checkpoint sidecar: {message}")]
    Sidecar {
        /// The sidecar.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// A tensor file whose length or SHA-256 differs from the one its sidecar records.
    #[error(
        "{path}: checkpoint tensor file is damaged or truncated ({problem}); \
         resume from an earlier checkpoint"
    )]
    Corrupt {
        /// The tensor file.
        path: PathBuf,
        /// Which check failed.
        problem: String,
    },
    /// A safetensors file libtorch could not write or read.
    #[error("{path}: {source}")]
    Safetensors {
        /// The tensor file.
        path: PathBuf,
        /// libtorch's error.
        #[source]
        source: tch::TchError,
    },
    /// Checkpoint tensors that do not match the network's variables (a missing name, another
    /// shape).
    #[error("{path}: {message}")]
    Tensors {
        /// The sidecar.
        path: PathBuf,
        /// Which variable does not match, and how.
        message: String,
    },
    /// No `checkpoints/latest` marker could be read.
    #[error("{path}: no checkpoint found ({source})")]
    Missing {
        /// The marker file.
        path: PathBuf,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint file could not be written atomically.
    #[error(transparent)]
    Write(#[from] files::WriteError),
    /// A checkpoint written by another network than the run's `config.toml` describes.
    #[error(
        "{path} was written by another network than the run's config.toml describes \
         ({difference}); the two must agree (restore the file or retrain)"
    )]
    OtherNetwork {
        /// The sidecar.
        path: PathBuf,
        /// The first line of the `[model]` tables that differs, in both versions.
        difference: String,
    },
}

/// Where the tensors of a checkpoint are and how to check them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TensorFile {
    /// File name, relative to the sidecar's folder.
    pub file: String,
    /// Length of the file in bytes.
    pub bytes: u64,
    /// SHA-256 of the file, lowercase hex.
    pub sha256: String,
}

/// The sidecar: all non-tensor state of a training run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sidecar {
    /// Version of the sidecar layout ([`FORMAT_VERSION`]).
    pub format: u32,
    /// Optimizer steps completed.
    pub step: u64,
    /// Seed of the pair sampler (batches are a function of seed and step).
    pub seed: u64,
    /// Updates applied by the network optimizer and by the edge optimizer.
    pub optimizer_steps: [u64; 2],
    /// Running average of each edge's normalized 3D length.
    pub length_averages: LengthAverages,
    /// The forward-motion loss's running convention (empty in checkpoints written before it
    /// existed).
    #[serde(default)]
    pub forward_averages: ForwardAverages,
    /// The cameras the corrections under `cameras.*` belong to, in their rows' order (empty
    /// without `train.cameras.refine`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub corrected_cameras: Vec<String>,
    /// The run's resolved preset (the network the tensors belong to).
    pub preset: Preset,
    /// The tensor file: the var-store variables by name, then the optimizer buffers under
    /// `optimizer/network/` and `optimizer/edges/`.
    pub tensors: TensorFile,
}

/// A loaded checkpoint.
pub struct Checkpoint {
    /// The sidecar read.
    pub sidecar: Sidecar,
    /// Every tensor of the tensor file by name, on the CPU.
    pub tensors: HashMap<String, Tensor>,
    /// The sidecar's path.
    pub path: PathBuf,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically (see `files::write_atomic`).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    Ok(files::write_atomic(path, bytes)?)
}

/// Length and SHA-256 (hex) of a file.
fn checksum(path: &Path) -> Result<(u64, String), CheckpointError> {
    use sha2::Digest;
    let mut file = std::fs::File::open(path).map_err(io_error(path))?;
    let mut hasher = sha2::Sha256::new();
    let mut buffer = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buffer).map_err(io_error(path))?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
        bytes += n as u64;
    }
    let digest = hasher.finalize();
    Ok((bytes, digest.iter().map(|b| format!("{b:02x}")).collect()))
}

/// Saves `tensors` and `sidecar` as `<dir>/<stem>.safetensors` + `<dir>/<stem>.json`
/// (the sidecar's `tensors` field is filled in here); returns the sidecar path.
pub fn save(
    dir: &Path,
    stem: &str,
    tensors: &[(String, Tensor)],
    mut sidecar: Sidecar,
) -> Result<PathBuf, CheckpointError> {
    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    // What a killed save left (temporaries of dead processes) goes first.
    files::remove_stale(dir)?;
    let file = format!("{stem}.safetensors");
    let tensor_path = dir.join(&file);
    let tmp = files::temporary_path(&tensor_path);
    let cpu: Vec<(String, Tensor)> = tensors
        .iter()
        .map(|(name, t)| {
            (
                name.clone(),
                t.detach().to_device(tch::Device::Cpu).contiguous(),
            )
        })
        .collect();
    Tensor::write_safetensors(&cpu, &tmp).map_err(|source| CheckpointError::Safetensors {
        path: tmp.clone(),
        source,
    })?;
    let (bytes, sha256) = checksum(&tmp)?;
    files::commit(&tmp, &tensor_path)?;
    sidecar.tensors = TensorFile {
        file,
        bytes,
        sha256,
    };
    let path = dir.join(format!("{stem}.json"));
    let json =
        serde_json::to_vec_pretty(&sidecar).map_err(|source| CheckpointError::SidecarJson {
            path: path.clone(),
            source,
        })?;
    write_atomic(&path, &json)?;
    Ok(path)
}

/// Largest sidecar read: a real one is a few kilobytes (the preset and one length average
/// per keypoint pair).
pub const MAX_SIDECAR_BYTES: u64 = 16 << 20;

/// Parses and checks the bytes of a sidecar; `path` names it in errors. Beyond the JSON
/// layout: the format version, a tensor file that is a plain `.safetensors` name in the
/// sidecar's folder with a 64-digit hex SHA-256, length averages with one `seen` flag per
/// finite value, optimizer counters that do not exceed the step, and a preset that passes
/// the preset's own checks.
pub fn parse_sidecar(bytes: &[u8], path: &Path) -> Result<Sidecar, CheckpointError> {
    let sidecar: Sidecar =
        serde_json::from_slice(bytes).map_err(|source| CheckpointError::SidecarJson {
            path: path.to_path_buf(),
            source,
        })?;
    let invalid = |message: String| CheckpointError::Sidecar {
        path: path.to_path_buf(),
        message,
    };
    if sidecar.format != FORMAT_VERSION {
        return Err(invalid(format!(
            "format {} is not the supported {FORMAT_VERSION}",
            sidecar.format
        )));
    }
    let file = &sidecar.tensors.file;
    let plain = Path::new(file)
        .file_name()
        .is_some_and(|name| name == std::ffi::OsStr::new(file));
    if !plain || !file.ends_with(".safetensors") {
        return Err(invalid(format!(
            "tensors.file {file:?} is not the name of a .safetensors file beside the sidecar"
        )));
    }
    let hex = &sidecar.tensors.sha256;
    if hex.len() != 64 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(invalid(format!(
            "tensors.sha256 {hex:?} is not a SHA-256 (64 hexadecimal digits)"
        )));
    }
    let lengths = &sidecar.length_averages;
    if lengths.values.len() != lengths.seen.len() {
        return Err(invalid(format!(
            "length_averages has {} values and {} seen flags",
            lengths.values.len(),
            lengths.seen.len()
        )));
    }
    if let Some(bad) = lengths.values.iter().find(|v| !v.is_finite()) {
        return Err(invalid(format!("length_averages holds {bad}")));
    }
    if let Some(&steps) = sidecar.optimizer_steps.iter().find(|&&n| n > sidecar.step) {
        return Err(invalid(format!(
            "optimizer_steps {steps} is more than the {} steps done",
            sidecar.step
        )));
    }
    let checked = sidecar
        .preset
        .to_toml()
        .and_then(|text| Preset::from_toml(&text));
    if let Err(error) = checked {
        return Err(invalid(format!("preset: {error}")));
    }
    Ok(sidecar)
}

/// Reads and checks the sidecar at `path` ([`parse_sidecar`]; at most
/// [`MAX_SIDECAR_BYTES`]).
pub fn read_sidecar(path: &Path) -> Result<Sidecar, CheckpointError> {
    let file = std::fs::File::open(path).map_err(io_error(path))?;
    let mut bytes = Vec::new();
    file.take(MAX_SIDECAR_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_error(path))?;
    if bytes.len() as u64 > MAX_SIDECAR_BYTES {
        return Err(CheckpointError::Sidecar {
            path: path.to_path_buf(),
            message: format!(
                "larger than {} MiB: not a checkpoint sidecar",
                MAX_SIDECAR_BYTES >> 20
            ),
        });
    }
    parse_sidecar(&bytes, path)
}

/// Loads the checkpoint whose sidecar is `path`, checking the sidecar ([`read_sidecar`])
/// and then the tensor file's length and checksum.
pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let sidecar = read_sidecar(path)?;
    let folder = path.parent().unwrap_or(Path::new("."));
    let tensor_path = folder.join(&sidecar.tensors.file);
    let (bytes, sha256) = checksum(&tensor_path)?;
    let corrupt = |problem: String| CheckpointError::Corrupt {
        path: tensor_path.clone(),
        problem,
    };
    if bytes != sidecar.tensors.bytes {
        return Err(corrupt(format!(
            "{bytes} bytes, the sidecar says {}",
            sidecar.tensors.bytes
        )));
    }
    if sha256 != sidecar.tensors.sha256 {
        return Err(corrupt(
            "its SHA-256 differs from the one in the sidecar".to_string(),
        ));
    }
    let tensors = Tensor::read_safetensors(&tensor_path)
        .map_err(|source| CheckpointError::Safetensors {
            path: tensor_path.clone(),
            source,
        })?
        .into_iter()
        .collect();
    Ok(Checkpoint {
        sidecar,
        tensors,
        path: path.to_path_buf(),
    })
}

/// Records `sidecar` (a path inside `checkpoints`) as the latest checkpoint (the run folder's
/// marker, `run::paths::mark_latest`).
pub fn set_latest(checkpoints: &Path, sidecar: &Path) -> Result<(), CheckpointError> {
    Ok(run::paths::mark_latest(checkpoints, sidecar)?)
}

/// The sidecar path recorded in `<checkpoints>/latest` (`run::paths::latest_sidecar`).
pub fn latest(checkpoints: &Path) -> Result<PathBuf, CheckpointError> {
    run::paths::latest_sidecar(checkpoints).map_err(|source| CheckpointError::Missing {
        path: checkpoints.join(run::paths::LATEST),
        source,
    })
}

/// Checks that the checkpoint was written by the network `model` describes (a preset edited
/// in `config.toml` or in the sidecar after training is refused, naming the first key that
/// differs).
pub fn check_network(
    saved: &Checkpoint,
    model: &preset::model::ModelConfig,
) -> Result<(), CheckpointError> {
    if &saved.sidecar.preset.model == model {
        return Ok(());
    }
    let lines = |m: &preset::model::ModelConfig| {
        toml::to_string(m)
            .unwrap_or_default()
            .lines()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let (saved_lines, config_lines) = (lines(&saved.sidecar.preset.model), lines(model));
    let difference = saved_lines
        .iter()
        .zip(&config_lines)
        .find(|(a, b)| a != b)
        .map(|(a, b)| format!("checkpoint: `{a}`, config.toml: `{b}`"))
        .unwrap_or_else(|| "the [model] tables differ".into());
    Err(CheckpointError::OtherNetwork {
        path: saved.path.clone(),
        difference,
    })
}

/// Copies the checkpoint's tensors into every variable of `vs` (same names and shapes);
/// a variable the checkpoint lacks is an error naming it.
pub fn load_weights(vs: &mut tch::nn::VarStore, saved: &Checkpoint) -> Result<(), CheckpointError> {
    let mismatch = |message: String| CheckpointError::Tensors {
        path: saved.path.clone(),
        message,
    };
    for (name, mut variable) in vs.variables() {
        let tensor = saved.tensors.get(&name).ok_or_else(|| {
            mismatch(format!("no tensor for variable '{name}' (another preset?)"))
        })?;
        if tensor.size() != variable.size() {
            return Err(mismatch(format!(
                "variable '{name}' has shape {:?} in the checkpoint, {:?} in the network",
                tensor.size(),
                variable.size()
            )));
        }
        tch::no_grad(|| variable.copy_(tensor));
    }
    Ok(())
}
