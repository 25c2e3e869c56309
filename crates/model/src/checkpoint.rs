//! Checkpoints: the var-store tensors and optimizer buffers in one safetensors file, and a
//! JSON sidecar (step, sampler seed, length averages, optimizer counters, the resolved preset,
//! and the byte length + SHA-256 of the tensor file). Both are written to a temporary file and
//! renamed into place, sidecar last, so a checkpoint whose sidecar exists is complete; the
//! length and checksum catch a tensor file damaged afterwards.

use crate::loss::LengthAverages;
use crate::preset::Preset;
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
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: invalid checkpoint sidecar: {message}")]
    Sidecar { path: PathBuf, message: String },
    #[error(
        "{path}: checkpoint tensor file is damaged or truncated ({problem}); \
         resume from an earlier checkpoint"
    )]
    Corrupt { path: PathBuf, problem: String },
    #[error("{path}: {message}")]
    Tensors { path: PathBuf, message: String },
    #[error("{path}: no checkpoint found ({message})")]
    Missing { path: PathBuf, message: String },
}

/// Where the tensors of a checkpoint are and how to check them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TensorFile {
    /// File name, relative to the sidecar's folder.
    pub file: String,
    pub bytes: u64,
    /// SHA-256 of the file, lowercase hex.
    pub sha256: String,
}

/// The sidecar: all non-tensor state of a training run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sidecar {
    pub format: u32,
    /// Optimizer steps completed.
    pub step: u64,
    /// Seed of the pair sampler (batches are a function of seed and step).
    pub seed: u64,
    /// Updates applied by the network optimizer and by the edge optimizer.
    pub optimizer_steps: [u64; 2],
    /// Running average of each edge's normalized 3D length.
    pub length_averages: LengthAverages,
    pub preset: Preset,
    pub tensors: TensorFile,
}

/// A loaded checkpoint.
pub struct Checkpoint {
    pub sidecar: Sidecar,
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

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let tmp = temporary_path(path);
    std::fs::write(&tmp, bytes).map_err(io_error(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_error(path))
}

fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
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
    let file = format!("{stem}.safetensors");
    let tensor_path = dir.join(&file);
    let tmp = temporary_path(&tensor_path);
    let cpu: Vec<(String, Tensor)> = tensors
        .iter()
        .map(|(name, t)| {
            (
                name.clone(),
                t.detach().to_device(tch::Device::Cpu).contiguous(),
            )
        })
        .collect();
    Tensor::write_safetensors(&cpu, &tmp).map_err(|e| CheckpointError::Tensors {
        path: tmp.clone(),
        message: e.to_string(),
    })?;
    let (bytes, sha256) = checksum(&tmp)?;
    std::fs::rename(&tmp, &tensor_path).map_err(io_error(&tensor_path))?;
    sidecar.tensors = TensorFile {
        file,
        bytes,
        sha256,
    };
    let path = dir.join(format!("{stem}.json"));
    let json = serde_json::to_vec_pretty(&sidecar).map_err(|e| CheckpointError::Sidecar {
        path: path.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&path, &json)?;
    Ok(path)
}

/// Loads the checkpoint whose sidecar is `path`, checking the tensor file's length and
/// checksum first.
pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let text = std::fs::read(path).map_err(io_error(path))?;
    let sidecar: Sidecar = serde_json::from_slice(&text).map_err(|e| CheckpointError::Sidecar {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if sidecar.format != FORMAT_VERSION {
        return Err(CheckpointError::Sidecar {
            path: path.to_path_buf(),
            message: format!(
                "format {} is not the supported {FORMAT_VERSION}",
                sidecar.format
            ),
        });
    }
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
        .map_err(|e| CheckpointError::Tensors {
            path: tensor_path.clone(),
            message: e.to_string(),
        })?
        .into_iter()
        .collect();
    Ok(Checkpoint {
        sidecar,
        tensors,
        path: path.to_path_buf(),
    })
}

/// Records `sidecar` (a path inside `checkpoints`) as the latest checkpoint.
pub fn set_latest(checkpoints: &Path, sidecar: &Path) -> Result<(), CheckpointError> {
    let name = sidecar
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    write_atomic(&checkpoints.join("latest"), format!("{name}\n").as_bytes())
}

/// The sidecar path recorded in `<checkpoints>/latest`.
pub fn latest(checkpoints: &Path) -> Result<PathBuf, CheckpointError> {
    let marker = checkpoints.join("latest");
    let name = std::fs::read_to_string(&marker).map_err(|e| CheckpointError::Missing {
        path: marker.clone(),
        message: e.to_string(),
    })?;
    Ok(checkpoints.join(name.trim()))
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
