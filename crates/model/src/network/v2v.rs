//! Volume-to-volume network rho (after V2V-PoseNet): 3D residual blocks, max-pool down,
//! transposed-convolution up, residual skip connections, 1x1x1 output to J channels.

use crate::flops;
use crate::network::encoder::{batch_norm_config, ConvBnOf};
use preset::model::{ConvInit, V2vConfig};
use tch::nn::{self, ModuleT};
use tch::Tensor;

mod pieces;
pub(crate) use pieces::Pieces;

/// 3D convolution + batch norm + optional in-place ReLU ("same" padding).
type ConvBn3 = ConvBnOf<nn::Conv3D>;

/// Weights of a 3D convolution from `a` to `b` channels with `kernel`^3 taps: tch's
/// Kaiming-uniform, or Xavier-normal (the authors' V2V) with std sqrt(2 / (fan_in + fan_out)).
fn init_3d(init: ConvInit, a: usize, b: usize, kernel: usize) -> nn::Init {
    match init {
        ConvInit::Kaiming => nn::init::DEFAULT_KAIMING_UNIFORM,
        ConvInit::Authors => {
            let taps = (kernel * kernel * kernel) as f64;
            nn::Init::Randn {
                mean: 0.0,
                stdev: (2.0 / ((a + b) as f64 * taps)).sqrt(),
            }
        }
    }
}

impl ConvBn3 {
    fn new(
        vs: &nn::Path,
        in_c: usize,
        out_c: usize,
        kernel: usize,
        relu: bool,
        init: ConvInit,
    ) -> Self {
        let config = nn::ConvConfig {
            padding: (kernel / 2) as i64,
            bias: false,
            ws_init: init_3d(init, in_c, out_c, kernel),
            ..Default::default()
        };
        ConvBnOf {
            conv: nn::conv3d(
                vs / "conv",
                in_c as i64,
                out_c as i64,
                kernel as i64,
                config,
            ),
            bn: nn::batch_norm3d(vs / "bn", out_c as i64, batch_norm_config()),
            relu,
        }
    }
}

/// Whether autograd records operations here (not inside `tch::no_grad`).
fn grad_enabled() -> bool {
    Tensor::zeros([1], (tch::Kind::Float, tch::Device::Cpu))
        .set_requires_grad(true)
        .g_mul_scalar(1.0)
        .requires_grad()
}

/// `x` `[N, C, D, H, W]` cross-correlated with `weight` `[O, C, k, k, k]` ("same" zero
/// padding, stride 1, no bias) -> `[N, O, D, H, W]`, as one 2D convolution of the
/// `[N D, C k, H, W]` depth-unfolded input with the `[O, C k, k, k]` weight.
pub fn conv3d_depth_unfolded(x: &Tensor, weight: &Tensor) -> Tensor {
    let s = x.size();
    let (n, c, d, h, w) = (s[0], s[1], s[2], s[3], s[4]);
    let ws = weight.size();
    let (o, k) = (ws[0], ws[2]);
    let p = k / 2;
    // [N, C, D + 2p, H, W] -> (a view) [N, C, D, H, W, k] -> [N, D, C, k, H, W] -> one
    // copy, [N D, C k, H, W].
    let columns = x
        .constant_pad_nd([0, 0, 0, 0, p, p])
        .unfold(2, k, 1)
        .permute([0, 2, 1, 5, 3, 4])
        .reshape([n * d, c * k, h, w]);
    let flat_weight = weight.reshape([o, c * k, k, k]);
    let y = columns.conv2d(&flat_weight, None::<Tensor>, [1, 1], [p, p], [1, 1], 1);
    flops::convolution(&columns, &flat_weight, &y);
    y.view([n, d, o, h, w])
        .permute([0, 2, 1, 3, 4])
        .contiguous()
}

/// Two 3x3x3 convolutions with a (1x1x1 when the width changes) shortcut.
#[derive(Debug)]
struct Res3d {
    a: ConvBn3,
    b: ConvBn3,
    shortcut: Option<ConvBn3>,
}

impl Res3d {
    fn new(vs: &nn::Path, in_c: usize, out_c: usize, init: ConvInit) -> Self {
        Res3d {
            a: ConvBn3::new(&(vs / "a"), in_c, out_c, 3, true, init),
            b: ConvBn3::new(&(vs / "b"), out_c, out_c, 3, false, init),
            shortcut: (in_c != out_c)
                .then(|| ConvBn3::new(&(vs / "skip"), in_c, out_c, 1, false, init)),
        }
    }

    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let body = self.b.forward_t(&self.a.forward_t(xs, train), train);
        let skip = match &self.shortcut {
            Some(s) => s.forward_t(xs, train),
            None => xs.shallow_clone(),
        };
        (body + skip).relu_()
    }

    fn batch_norms(&self) -> impl Iterator<Item = &nn::BatchNorm> {
        [Some(&self.a), Some(&self.b), self.shortcut.as_ref()]
            .into_iter()
            .flatten()
            .map(|c| &c.bn)
    }
}

/// One level below the finest: pool, residual block in, (deeper levels), upsample, skip.
#[derive(Debug)]
struct Level {
    down: Res3d,
    skip: Res3d,
    up: nn::ConvTranspose3D,
    up_bn: nn::BatchNorm,
    merge: Res3d,
}

/// The volume-to-volume network rho: the view-aggregated heatmap volumes `[N, C, B, B, B]` ->
/// one raw (pre-softmax) volume per keypoint, `[N, J, B, B, B]`, at the same resolution; the
/// 3D soft-argmax takes the keypoints from them. A front convolution and residual blocks,
/// an encoder-decoder over `widths.len()` resolution levels (B halves per level) with
/// residual skips at every level, 1x1x1 layers and the output convolution. With the authors'
/// counts (3 front blocks, 2 middle blocks, 2 back layers) block for block their V2V: our
/// level-0 merge block is their back `Res3DBlock`, the level merges their `decoder_res`.
#[derive(Debug)]
pub struct V2v {
    front: ConvBn3,
    front_res: Vec<Res3d>,
    levels: Vec<Level>,
    middle: Vec<Res3d>,
    back: Vec<ConvBn3>,
    out: nn::Conv3D,
}

impl V2v {
    /// `in_c` aggregated heatmap channels -> `out_c` (= J) keypoint volumes.
    pub fn new(
        vs: &nn::Path,
        config: &V2vConfig,
        in_c: usize,
        out_c: usize,
        init: ConvInit,
    ) -> Self {
        let w = &config.widths;
        let levels = (1..w.len())
            .map(|i| {
                let p = vs / format!("level{i}");
                let up_config = nn::ConvTransposeConfig {
                    stride: 2,
                    bias: false,
                    ws_init: init_3d(init, w[i], w[i - 1], 2),
                    ..Default::default()
                };
                Level {
                    down: Res3d::new(&(&p / "down"), w[i - 1], w[i], init),
                    skip: Res3d::new(&(&p / "skip"), w[i - 1], w[i - 1], init),
                    up: nn::conv_transpose3d(&p / "up", w[i] as i64, w[i - 1] as i64, 2, up_config),
                    up_bn: nn::batch_norm3d(&p / "up_bn", w[i - 1] as i64, batch_norm_config()),
                    merge: Res3d::new(&(&p / "merge"), w[i - 1], w[i - 1], init),
                }
            })
            .collect();
        let deepest = w[w.len() - 1];
        let front = config.front_width.unwrap_or(w[0]);
        // Paths of the first block of each group as before, so older checkpoints still load.
        let numbered = |name: &str, i: usize| {
            if i == 0 {
                vs / name
            } else {
                vs / format!("{name}{i}")
            }
        };
        let out_config = nn::ConvConfig {
            ws_init: init_3d(init, w[0], out_c, 1),
            ..Default::default()
        };
        V2v {
            front: ConvBn3::new(
                &(vs / "front"),
                in_c,
                front,
                config.front_kernel,
                true,
                init,
            ),
            front_res: (0..config.front_blocks)
                .map(|i| {
                    let a = if i == 0 { front } else { w[0] };
                    Res3d::new(&numbered("front_res", i), a, w[0], init)
                })
                .collect(),
            levels,
            middle: (0..config.middle_blocks)
                .map(|i| Res3d::new(&numbered("middle", i), deepest, deepest, init))
                .collect(),
            back: (0..config.back_layers)
                .map(|i| ConvBn3::new(&numbered("back", i), w[0], w[0], 1, true, init))
                .collect(),
            out: nn::conv3d(vs / "out", w[0] as i64, out_c as i64, 1, out_config),
        }
    }

    /// `[N, C, B, B, B]` -> `[N, J, B, B, B]`.
    pub fn forward_t(&self, volumes: &Tensor, train: bool) -> Tensor {
        let x = self.front_layer(volumes, train);
        let x = self
            .front_res
            .iter()
            .fold(x, |x, block| block.forward_t(&x, train));
        self.back_and_out(&self.level(0, &x, train), train)
    }

    /// The 1x1x1 back layers and the output convolution.
    fn back_and_out(&self, x: &Tensor, train: bool) -> Tensor {
        let x = self
            .back
            .iter()
            .fold(x.shallow_clone(), |x, layer| layer.forward_t(&x, train));
        flops::apply(&x, &self.out)
    }

    /// The front convolution + batch norm + ReLU. A large kernel (the paper's 7^3) is run,
    /// when autograd records, as a 2D convolution over depth-unfolded input (the k depth
    /// slices side by side as channels: the same multiply-adds), because libtorch's CPU
    /// weight gradient of a 3D convolution is several times slower than of a 2D one
    /// (measured for 32 -> 16 channels at 64^3: 3D backward 21.6 s, unfolded 12.2 s); the
    /// 3D convolution's own forward is faster, so it serves passes without autograd.
    fn front_layer(&self, volumes: &Tensor, train: bool) -> Tensor {
        let front = &self.front;
        let kernel = front.conv.ws.size()[2];
        if kernel < 5 || !grad_enabled() {
            return front.forward_t(volumes, train);
        }
        let y = conv3d_depth_unfolded(volumes, &front.conv.ws);
        let mut y = y.apply_t(&front.bn, train);
        if front.relu {
            y = y.relu_();
        }
        y
    }

    /// Every batch norm, whose running statistics a recomputed forward pass must not move.
    pub(crate) fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        let mut norms = vec![&self.front.bn];
        norms.extend(self.back.iter().map(|layer| &layer.bn));
        norms.extend(self.front_res.iter().flat_map(Res3d::batch_norms));
        norms.extend(self.middle.iter().flat_map(Res3d::batch_norms));
        for level in &self.levels {
            norms.push(&level.up_bn);
            for block in [&level.down, &level.skip, &level.merge] {
                norms.extend(block.batch_norms());
            }
        }
        norms
    }

    /// Encoder-decoder from level `i` (input at that level's resolution and width).
    fn level(&self, i: usize, x: &Tensor, train: bool) -> Tensor {
        let Some(level) = self.levels.get(i) else {
            return self
                .middle
                .iter()
                .fold(x.shallow_clone(), |x, block| block.forward_t(&x, train));
        };
        let skip = level.skip.forward_t(x, train);
        level
            .merge
            .forward_t(&(self.descend(i, x, train) + skip), train)
    }

    /// Level `i`'s path through the coarser levels: pool, residual block in, (deeper levels),
    /// upsample back to level `i`'s resolution and width.
    fn descend(&self, i: usize, x: &Tensor, train: bool) -> Tensor {
        let level = &self.levels[i];
        let pooled = x.max_pool3d([2, 2, 2], [2, 2, 2], [0, 0, 0], [1, 1, 1], false);
        let deeper = self.level(i + 1, &level.down.forward_t(&pooled, train), train);
        flops::apply_transposed(&deeper, &level.up)
            .apply_t(&level.up_bn, train)
            .relu_()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{Device, Kind};

    #[test]
    fn the_depth_unfolded_convolution_is_the_3d_convolution() {
        tch::manual_seed(3);
        let x = Tensor::randn([2, 3, 5, 6, 7], (Kind::Double, Device::Cpu));
        let weight = Tensor::randn([4, 3, 5, 5, 5], (Kind::Double, Device::Cpu));
        let expected = x.conv3d(&weight, None::<Tensor>, [1, 1, 1], [2, 2, 2], [1, 1, 1], 1);
        let unfolded = conv3d_depth_unfolded(&x, &weight);
        assert_eq!(unfolded.size(), expected.size());
        assert!(unfolded.allclose(&expected, 1e-10, 1e-10, false));
    }
}
