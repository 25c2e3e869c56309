//! Volume-to-volume network rho (after V2V-PoseNet): 3D residual blocks, max-pool down,
//! transposed-convolution up, residual skip connections, 1x1x1 output to J channels.

use crate::bench::flops;
use crate::network::config::V2vConfig;
use crate::network::encoder::ConvBnOf;
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// 3D convolution + batch norm + optional in-place ReLU ("same" padding).
type ConvBn3 = ConvBnOf<nn::Conv3D>;

impl ConvBn3 {
    fn new(vs: &nn::Path, in_c: usize, out_c: usize, kernel: usize, relu: bool) -> Self {
        let config = nn::ConvConfig {
            padding: (kernel / 2) as i64,
            bias: false,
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
            bn: nn::batch_norm3d(vs / "bn", out_c as i64, Default::default()),
            relu,
        }
    }
}

/// Two 3x3x3 convolutions with a (1x1x1 when the width changes) shortcut.
#[derive(Debug)]
struct Res3d {
    a: ConvBn3,
    b: ConvBn3,
    shortcut: Option<ConvBn3>,
}

impl Res3d {
    fn new(vs: &nn::Path, in_c: usize, out_c: usize) -> Self {
        Res3d {
            a: ConvBn3::new(&(vs / "a"), in_c, out_c, 3, true),
            b: ConvBn3::new(&(vs / "b"), out_c, out_c, 3, false),
            shortcut: (in_c != out_c).then(|| ConvBn3::new(&(vs / "skip"), in_c, out_c, 1, false)),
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
/// 3D soft-argmax takes the keypoints from them. An encoder-decoder over `widths.len()`
/// resolution levels (B halves per level), with residual skips at every level.
#[derive(Debug)]
pub struct V2v {
    front: ConvBn3,
    front_res: Res3d,
    levels: Vec<Level>,
    middle: Res3d,
    back: ConvBn3,
    out: nn::Conv3D,
}

impl V2v {
    /// `in_c` aggregated heatmap channels -> `out_c` (= J) keypoint volumes.
    pub fn new(vs: &nn::Path, config: &V2vConfig, in_c: usize, out_c: usize) -> Self {
        let w = &config.widths;
        let levels = (1..w.len())
            .map(|i| {
                let p = vs / format!("level{i}");
                let up_config = nn::ConvTransposeConfig {
                    stride: 2,
                    bias: false,
                    ..Default::default()
                };
                Level {
                    down: Res3d::new(&(&p / "down"), w[i - 1], w[i]),
                    skip: Res3d::new(&(&p / "skip"), w[i - 1], w[i - 1]),
                    up: nn::conv_transpose3d(&p / "up", w[i] as i64, w[i - 1] as i64, 2, up_config),
                    up_bn: nn::batch_norm3d(&p / "up_bn", w[i - 1] as i64, Default::default()),
                    merge: Res3d::new(&(&p / "merge"), w[i - 1], w[i - 1]),
                }
            })
            .collect();
        let deepest = w[w.len() - 1];
        let front = config.front_width.unwrap_or(w[0]);
        V2v {
            front: ConvBn3::new(&(vs / "front"), in_c, front, config.front_kernel, true),
            front_res: Res3d::new(&(vs / "front_res"), front, w[0]),
            levels,
            middle: Res3d::new(&(vs / "middle"), deepest, deepest),
            back: ConvBn3::new(&(vs / "back"), w[0], w[0], 1, true),
            out: nn::conv3d(vs / "out", w[0] as i64, out_c as i64, 1, Default::default()),
        }
    }

    /// `[N, C, B, B, B]` -> `[N, J, B, B, B]`.
    pub fn forward_t(&self, volumes: &Tensor, train: bool) -> Tensor {
        let x = self
            .front_res
            .forward_t(&self.front.forward_t(volumes, train), train);
        let x = self.level(0, &x, train);
        flops::apply(&self.back.forward_t(&x, train), &self.out)
    }

    /// Every batch norm, whose running statistics a recomputed forward pass must not move.
    fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        let mut norms = vec![&self.front.bn, &self.back.bn];
        norms.extend(self.front_res.batch_norms());
        norms.extend(self.middle.batch_norms());
        for level in &self.levels {
            norms.push(&level.up_bn);
            for block in [&level.down, &level.skip, &level.merge] {
                norms.extend(block.batch_norms());
            }
        }
        norms
    }

    /// Copies of every batch norm's running mean and variance.
    pub fn running_statistics(&self) -> Vec<(Tensor, Tensor)> {
        self.batch_norms()
            .iter()
            .map(|bn| (bn.running_mean.copy(), bn.running_var.copy()))
            .collect()
    }

    /// Puts back statistics from [`Self::running_statistics`], after a recomputed pass
    /// (whose backward pass has run: batch norm keeps the statistics for it) moved them.
    pub fn restore_running_statistics(&self, saved: &[(Tensor, Tensor)]) {
        tch::no_grad(|| {
            for (bn, (mean, var)) in self.batch_norms().iter().zip(saved) {
                bn.running_mean.shallow_clone().copy_(mean);
                bn.running_var.shallow_clone().copy_(var);
            }
        });
    }

    /// Encoder-decoder from level `i` (input at that level's resolution and width).
    fn level(&self, i: usize, x: &Tensor, train: bool) -> Tensor {
        let Some(level) = self.levels.get(i) else {
            return self.middle.forward_t(x, train);
        };
        let skip = level.skip.forward_t(x, train);
        let pooled = x.max_pool3d([2, 2, 2], [2, 2, 2], [0, 0, 0], [1, 1, 1], false);
        let deeper = self.level(i + 1, &level.down.forward_t(&pooled, train), train);
        let up = flops::apply_transposed(&deeper, &level.up)
            .apply_t(&level.up_bn, train)
            .relu_();
        level.merge.forward_t(&(up + skip), train)
    }
}
