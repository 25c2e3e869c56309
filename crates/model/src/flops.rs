//! Counts the multiply-adds of the convolutions a pass runs (forward, and the backward
//! passes autograd will run for them), for the achieved-GFLOP/s figures of the benchmark
//! ([`crate::bench`]); every convolution of the network and of the VGG16 reports here.
//! Counting is off unless a [`count`] call is running; each convolution adds one relaxed
//! atomic load when it is off.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use tch::nn::{self, Module};
use tch::Tensor;

static COUNTING: AtomicBool = AtomicBool::new(false);
static MULTIPLY_ADDS: AtomicU64 = AtomicU64::new(0);

/// Runs `f` and returns its result with the convolution multiply-adds it ran or set up for
/// backward. Not re-entrant; meant for a benchmark's single thread of passes.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, u64) {
    MULTIPLY_ADDS.store(0, Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    let result = f();
    COUNTING.store(false, Ordering::Relaxed);
    (result, MULTIPLY_ADDS.load(Ordering::Relaxed))
}

/// `input.apply(conv)`, counted.
pub fn apply<ND>(input: &Tensor, conv: &nn::Conv<ND>) -> Tensor
where
    nn::Conv<ND>: Module,
{
    let output = input.apply(conv);
    convolution(input, &conv.ws, &output);
    output
}

/// `input.apply(conv)` for a transposed convolution, counted.
pub fn apply_transposed<ND>(input: &Tensor, conv: &nn::ConvTransposeND<ND>) -> Tensor
where
    nn::ConvTransposeND<ND>: Module,
{
    let output = input.apply(conv);
    transposed_convolution(input, &conv.ws, &output);
    output
}

/// Records a convolution `input` * `weight` (`[out, in / groups, k..]`) -> `output`.
pub fn convolution(input: &Tensor, weight: &Tensor, output: &Tensor) {
    if COUNTING.load(Ordering::Relaxed) {
        let per_output = weight.numel() as u64 / weight.size()[0] as u64;
        record(input, weight, output, output.numel() as u64 * per_output);
    }
}

/// Records a transposed convolution `input` * `weight` (`[in, out / groups, k..]`).
pub fn transposed_convolution(input: &Tensor, weight: &Tensor, output: &Tensor) {
    if COUNTING.load(Ordering::Relaxed) {
        let per_input = weight.numel() as u64 / weight.size()[0] as u64;
        record(input, weight, output, input.numel() as u64 * per_input);
    }
}

/// The forward multiply-adds plus, when the output has a graph, as many again for the
/// weight gradient and for the input gradient where those are needed.
fn record(input: &Tensor, weight: &Tensor, output: &Tensor, forward: u64) {
    let backward = if output.requires_grad() {
        u64::from(weight.requires_grad()) + u64::from(input.requires_grad())
    } else {
        0
    };
    MULTIPLY_ADDS.fetch_add(forward * (1 + backward), Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{Device, Kind};

    #[test]
    fn counts_forward_and_the_backward_passes_autograd_runs() {
        let input = Tensor::ones([2, 3, 8, 8], (Kind::Float, Device::Cpu));
        let weight = Tensor::ones([4, 3, 3, 3], (Kind::Float, Device::Cpu));
        let conv = |x: &Tensor, w: &Tensor| {
            let y = x.conv2d(w, None::<Tensor>, [1, 1], [1, 1], [1, 1], 1);
            convolution(x, w, &y);
            y
        };
        // 2 x 4 x 8 x 8 outputs of 3 x 3 x 3 multiply-adds each.
        let forward = 2 * 4 * 64 * 27;
        assert_eq!(count(|| conv(&input, &weight)).1, forward);
        let trained = weight.set_requires_grad(true);
        assert_eq!(count(|| conv(&input, &trained)).1, 2 * forward);
        let both = input.set_requires_grad(true);
        assert_eq!(count(|| conv(&both, &trained)).1, 3 * forward);
        assert_eq!(count(|| tch::no_grad(|| conv(&both, &trained))).1, forward);
        // Stride-2 transposed 2 x 2 x 2: each input voxel feeds 5 x 8 outputs.
        let volume = Tensor::ones([1, 6, 4, 4, 4], (Kind::Float, Device::Cpu));
        let up = Tensor::ones([6, 5, 2, 2, 2], (Kind::Float, Device::Cpu));
        let (_, macs) = count(|| {
            let y = volume.conv_transpose3d(&up, None::<Tensor>, [2; 3], [0; 3], [0; 3], 1, [1; 3]);
            transposed_convolution(&volume, &up, &y);
        });
        assert_eq!(macs, 6 * 64 * 5 * 8);
        assert_eq!(count(|| 0).1, 0);
    }
}
