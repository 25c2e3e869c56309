//! Appearance encoder Phi: a ResNet-50 or a small residual CNN, both returning a feature
//! pyramid at strides 4, 8, 16 and 32 of the input; plus the 2D conv building blocks the
//! head and the reconstruction decoder share.

use crate::bench::flops;
use crate::network::config::EncoderConfig;
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// Convolution `C` (2D or 3D; no bias: a batch norm follows) + batch norm + optional ReLU
/// (in place: batch norm keeps its input, not its output, for the backward pass).
#[derive(Debug)]
pub struct ConvBnOf<C> {
    pub(crate) conv: C,
    pub(crate) bn: nn::BatchNorm,
    pub(crate) relu: bool,
}

/// The 2D [`ConvBnOf`] of the encoder, the head and the decoder.
pub type ConvBn = ConvBnOf<nn::Conv2D>;

impl ConvBn {
    /// `in_c` -> `out_c` channels, square `kernel`, `stride`, "same" padding.
    pub fn new(
        vs: &nn::Path,
        in_c: usize,
        out_c: usize,
        kernel: usize,
        stride: usize,
        relu: bool,
    ) -> Self {
        let config = nn::ConvConfig {
            stride: stride as i64,
            padding: (kernel / 2) as i64,
            bias: false,
            ..Default::default()
        };
        ConvBn {
            conv: nn::conv2d(
                vs / "conv",
                in_c as i64,
                out_c as i64,
                kernel as i64,
                config,
            ),
            bn: nn::batch_norm2d(vs / "bn", out_c as i64, Default::default()),
            relu,
        }
    }
}

impl<ND> ModuleT for ConvBnOf<nn::Conv<ND>>
where
    nn::Conv<ND>: nn::Module,
    ND: std::fmt::Debug,
{
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let mut ys = flops::apply(xs, &self.conv).apply_t(&self.bn, train);
        if self.relu {
            ys.relu_()
        } else {
            ys
        }
    }
}

/// A residual block: basic (two 3x3) or bottleneck (1x1, 3x3, 1x1 with 4x expansion),
/// a projection shortcut when the shape changes.
#[derive(Debug)]
struct Residual {
    body: Vec<ConvBn>,
    shortcut: Option<ConvBn>,
}

impl Residual {
    fn basic(vs: &nn::Path, in_c: usize, out_c: usize, stride: usize) -> Self {
        let body = vec![
            ConvBn::new(&(vs / "a"), in_c, out_c, 3, stride, true),
            ConvBn::new(&(vs / "b"), out_c, out_c, 3, 1, false),
        ];
        Residual {
            body,
            shortcut: (stride != 1 || in_c != out_c)
                .then(|| ConvBn::new(&(vs / "down"), in_c, out_c, 1, stride, false)),
        }
    }

    fn bottleneck(vs: &nn::Path, in_c: usize, planes: usize, stride: usize) -> Self {
        let out_c = 4 * planes;
        let body = vec![
            ConvBn::new(&(vs / "a"), in_c, planes, 1, 1, true),
            ConvBn::new(&(vs / "b"), planes, planes, 3, stride, true),
            ConvBn::new(&(vs / "c"), planes, out_c, 1, 1, false),
        ];
        Residual {
            body,
            shortcut: (stride != 1 || in_c != out_c)
                .then(|| ConvBn::new(&(vs / "down"), in_c, out_c, 1, stride, false)),
        }
    }
}

impl ModuleT for Residual {
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        let body = self
            .body
            .iter()
            .fold(xs.shallow_clone(), |x, layer| layer.forward_t(&x, train));
        let skip = match &self.shortcut {
            Some(shortcut) => shortcut.forward_t(xs, train),
            None => xs.shallow_clone(),
        };
        (body + skip).relu_()
    }
}

/// The appearance encoder Phi: a stem then four stages. The M V images of M frame sets
/// `[M V, 3, H, W]` (floats in [0, 1]) -> a feature pyramid of four levels
/// `[M V, widths[i], H/s, W/s]` at strides s = 4, 8, 16, 32, finest first; the geometry head
/// reads all four, the decoder the deepest (F = `widths[3]` channels).
#[derive(Debug)]
pub struct Encoder {
    stem: ConvBn,
    /// ResNet's 3x3 stride-2 max pool after the stem.
    stem_pool: bool,
    stages: Vec<Vec<Residual>>,
    widths: [usize; 4],
}

impl Encoder {
    /// Builds the encoder `config` describes under `vs` (randomly initialized).
    pub fn new(vs: &nn::Path, config: &EncoderConfig) -> Self {
        match config {
            EncoderConfig::Resnet50 {} => {
                let stem = ConvBn::new(&(vs / "stem"), 3, 64, 7, 2, true);
                let mut in_c = 64;
                let stages = [(64, 3, 1), (128, 4, 2), (256, 6, 2), (512, 3, 2)]
                    .iter()
                    .enumerate()
                    .map(|(s, &(planes, blocks, stride))| {
                        (0..blocks)
                            .map(|i| {
                                let block = Residual::bottleneck(
                                    &(vs / format!("stage{s}") / i),
                                    in_c,
                                    planes,
                                    if i == 0 { stride } else { 1 },
                                );
                                in_c = 4 * planes;
                                block
                            })
                            .collect()
                    })
                    .collect();
                Encoder {
                    stem,
                    stem_pool: true,
                    stages,
                    widths: [256, 512, 1024, 2048],
                }
            }
            EncoderConfig::Small { widths, blocks } => {
                let stem_width = (widths[0] / 2).max(1);
                let stem = ConvBn::new(&(vs / "stem"), 3, stem_width, 3, 2, true);
                let mut in_c = stem_width;
                let stages = widths
                    .iter()
                    .zip(blocks)
                    .enumerate()
                    .map(|(s, (&width, &count))| {
                        (0..count.max(1))
                            .map(|i| {
                                let stride = if i == 0 { 2 } else { 1 };
                                let block = Residual::basic(
                                    &(vs / format!("stage{s}") / i),
                                    in_c,
                                    width,
                                    stride,
                                );
                                in_c = width;
                                block
                            })
                            .collect()
                    })
                    .collect();
                Encoder {
                    stem,
                    stem_pool: false,
                    stages,
                    widths: [widths[0], widths[1], widths[2], widths[3]],
                }
            }
        }
    }

    /// Channel widths of the pyramid levels (strides 4, 8, 16, 32).
    pub fn widths(&self) -> [usize; 4] {
        self.widths
    }

    /// Images `[M, 3, H, W]` -> features at strides 4, 8, 16, 32 (`[M, widths[i], H/s, W/s]`).
    pub fn forward_t(&self, images: &Tensor, train: bool) -> Vec<Tensor> {
        let mut x = self.stem.forward_t(images, train);
        if self.stem_pool {
            x = x.max_pool2d([3, 3], [2, 2], [1, 1], [1, 1], false);
        }
        self.stages
            .iter()
            .map(|stage| {
                x = stage
                    .iter()
                    .fold(x.shallow_clone(), |y, block| block.forward_t(&y, train));
                x.shallow_clone()
            })
            .collect()
    }
}
