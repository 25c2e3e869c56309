//! The disk a run takes, estimated before its first step (so that `train` refuses a full
//! disk before it makes the run folder): every checkpoint it will write, each the network's
//! variables and the optimizers' buffers (one per trainable tensor for SGD, two for Adam) in
//! a safetensors file with its JSON sidecar, and a line of `metrics.jsonl` per step.

use super::setup::Setup;
use preset::train::OptimizerKind;
use std::path::Path;
use tch::Tensor;

/// Bytes of a safetensors file's header per tensor (its name, kind, shape and offsets).
const HEADER_BYTES_PER_TENSOR: u128 = 160;
/// Bytes of a sidecar beyond its length averages (the preset, counters, checksum).
const SIDECAR_BYTES: u128 = 64 << 10;
/// Bytes of a sidecar per keypoint pair (a length average and its flag, as JSON).
const SIDECAR_BYTES_PER_PAIR: u128 = 64;
/// Bytes of one step's line of `metrics.jsonl` (365 measured on the smoke preset).
const METRICS_LINE_BYTES: u128 = 1024;

/// Bytes of `tensors` in a safetensors file: their elements and their header entries.
fn tensor_bytes(tensors: &[(String, Tensor)]) -> u128 {
    tensors
        .iter()
        .map(|(name, t)| {
            let elements = t.numel() as u128 * t.kind().elt_size_in_bytes() as u128;
            elements + HEADER_BYTES_PER_TENSOR + name.len() as u128
        })
        .sum()
}

/// Buffers an optimizer keeps per trainable tensor.
fn buffers(kind: OptimizerKind) -> u128 {
    match kind {
        OptimizerKind::Sgd => 1,
        OptimizerKind::Adam => 2,
    }
}

/// Checkpoints a run writes from step `done` to `total` when it checkpoints `every` steps:
/// one at each multiple of `every`, one at the end when that is not one, the final weights,
/// and one more on a stop.
pub fn checkpoints_written(done: u64, total: u64, every: u64) -> u128 {
    let every = every.max(1);
    let multiples = total / every - done.min(total) / every;
    let last = u64::from(!total.is_multiple_of(every) && total > done);
    u128::from(multiples + last) + 2
}

/// Bytes of one checkpoint: the tensor file (`weights`: every variable; `trainable`: the
/// trainable network and edge tensors, each with its optimizer's buffers) and the sidecar of
/// `keypoints` keypoints.
pub fn checkpoint_bytes(weights: u128, trainable: [(u128, u128); 2], keypoints: usize) -> u128 {
    let buffers: u128 = trainable.iter().map(|(bytes, count)| bytes * count).sum();
    let pairs = (keypoints * keypoints.saturating_sub(1) / 2) as u128;
    weights + buffers + SIDECAR_BYTES + pairs * SIDECAR_BYTES_PER_PAIR
}

impl Setup {
    /// What training the run `run` from step `done` to the preset's total writes on disk.
    pub fn disk_need(&self, run: &Path, done: u64) -> files::DiskNeed {
        let train = &self.preset.train;
        let (network, edges) = self.parameter_groups();
        let one = checkpoint_bytes(
            tensor_bytes(&self.weights()),
            [
                (tensor_bytes(&network), buffers(train.optimizer.kind)),
                (tensor_bytes(&edges), buffers(train.edge_optimizer.kind)),
            ],
            self.preset.model.keypoints,
        );
        let count = checkpoints_written(done, train.steps, train.checkpoint_every);
        let steps = u128::from(train.steps.saturating_sub(done));
        files::DiskNeed {
            path: run.to_path_buf(),
            bytes: count * one + steps * METRICS_LINE_BYTES,
            what: format!(
                "{count} checkpoints of {} (steps {done} to {}, one every {}) and the metrics log",
                files::human_bytes(one),
                train.steps,
                train.checkpoint_every
            ),
            advice:
                "checkpoint less often (--set train.checkpoint_every=N), or train fewer --steps"
                    .into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_counted_at_each_multiple_the_end_the_final_and_a_stop() {
        // Steps 4 and 8, the end at 10, final, a stop.
        assert_eq!(checkpoints_written(0, 10, 4), 5);
        // Steps 4 and 8 (the end), final, a stop.
        assert_eq!(checkpoints_written(0, 8, 4), 4);
        // Resumed at 8 of 10: the end at 10, final, a stop.
        assert_eq!(checkpoints_written(8, 10, 4), 3);
        // Nothing left to train: final, a stop.
        assert_eq!(checkpoints_written(10, 10, 4), 2);
    }

    #[test]
    fn a_checkpoint_holds_the_variables_each_buffer_and_the_sidecar() {
        // 1000 bytes of variables, 600 trainable under Adam, 40 of edges under SGD, 4
        // keypoints (6 pairs).
        assert_eq!(
            checkpoint_bytes(1000, [(600, 2), (40, 1)], 4),
            1000 + 1200 + 40 + SIDECAR_BYTES + 6 * 64
        );
        let tensors = vec![(
            "a.weight".to_string(),
            Tensor::zeros([3, 5], tch::kind::FLOAT_CPU),
        )];
        assert_eq!(tensor_bytes(&tensors), 60 + HEADER_BYTES_PER_TENSOR + 8);
    }
}
