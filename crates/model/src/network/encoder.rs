//! Appearance encoder Phi: a ResNet-50, the ImageNet VGG16 convolutions or a small residual
//! CNN, each returning a feature pyramid at strides 4, 8, 16 and 32 of the input; plus the 2D
//! conv building blocks the head and the reconstruction decoder share.

use crate::flops;
use crate::vgg16::{imagenet_normalize, vgg16_weights, BLOCK_STARTS, LAYERS, POOL_AFTER};
use crate::ModelError;
use preset::model::EncoderConfig;
use tch::nn::{self, ModuleT};
use tch::{Device, Tensor};

/// Batch norm with PyTorch's starting values, scale 1 and shift 0 (tch's default draws the
/// scale from U(0, 1); `network::Bkind3d` redraws the scales from it where
/// `model.batch_norm_scale = "uniform"`).
pub fn batch_norm_config() -> nn::BatchNormConfig {
    nn::BatchNormConfig {
        ws_init: nn::Init::Const(1.0),
        bs_init: nn::Init::Const(0.0),
        ..Default::default()
    }
}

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
    /// `in_c` -> `out_c` channels, square `kernel`, `stride`, "same" padding, tch's
    /// Kaiming-uniform weights.
    pub fn new(
        vs: &nn::Path,
        in_c: usize,
        out_c: usize,
        kernel: usize,
        stride: usize,
        relu: bool,
    ) -> Self {
        Self::with_init(
            vs,
            in_c,
            out_c,
            kernel,
            stride,
            relu,
            nn::init::DEFAULT_KAIMING_UNIFORM,
        )
    }

    /// [`ConvBn::new`] with the convolution weights drawn from `init`.
    pub fn with_init(
        vs: &nn::Path,
        in_c: usize,
        out_c: usize,
        kernel: usize,
        stride: usize,
        relu: bool,
        init: nn::Init,
    ) -> Self {
        let config = nn::ConvConfig {
            stride: stride as i64,
            padding: (kernel / 2) as i64,
            bias: false,
            ws_init: init,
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
            bn: nn::batch_norm2d(vs / "bn", out_c as i64, batch_norm_config()),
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

    fn batch_norms(&self) -> impl Iterator<Item = &nn::BatchNorm> {
        self.body
            .iter()
            .chain(&self.shortcut)
            .map(|layer| &layer.bn)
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

/// The ImageNet VGG16 convolutions as trainable variables (the frozen ones without
/// gradients), with the max pools between blocks.
#[derive(Debug)]
struct VggStack {
    /// (weight `[O, I, 3, 3]`, bias `[O]`) per conv layer of `vgg16::LAYERS`.
    layers: Vec<(Tensor, Tensor)>,
    /// Conv layers before this index are frozen.
    first_trained: usize,
}

impl VggStack {
    fn new(vs: &nn::Path, frozen_blocks: usize) -> Result<Self, ModelError> {
        let pretrained = vgg16_weights(Device::Cpu)?;
        let first_trained = BLOCK_STARTS
            .get(frozen_blocks)
            .copied()
            .unwrap_or(LAYERS.len());
        let layers = LAYERS
            .iter()
            .zip(pretrained)
            .enumerate()
            .map(|(i, (name, (weight, bias)))| {
                let path = vs / *name;
                let var = |suffix: &str, value: &Tensor| {
                    if i >= first_trained {
                        path.var_copy(suffix, value)
                    } else {
                        let frozen = path.zeros_no_train(suffix, &value.size());
                        tch::no_grad(|| frozen.shallow_clone().copy_(value));
                        frozen
                    }
                };
                (var("weight", &weight), var("bias", &bias))
            })
            .collect();
        Ok(VggStack {
            layers,
            first_trained,
        })
    }

    /// Images in [0, 1] -> relu3_3, relu4_3, relu5_3 and pool5 (strides 4, 8, 16, 32).
    fn forward(&self, images: &Tensor) -> Vec<Tensor> {
        let mut x = imagenet_normalize(images);
        let mut out = Vec::with_capacity(4);
        for (i, (weight, bias)) in self.layers.iter().enumerate() {
            if i == self.first_trained && i > 0 {
                // Everything below is frozen: no backward pass through it.
                x = x.detach();
            }
            let mut y = if i < self.first_trained {
                tch::no_grad(|| x.conv2d(weight, Some(bias), [1, 1], [1, 1], [1, 1], 1))
            } else {
                x.conv2d(weight, Some(bias), [1, 1], [1, 1], [1, 1], 1)
            };
            flops::convolution(&x, weight, &y);
            x = y.relu_();
            if [6, 9, 12].contains(&i) {
                out.push(x.shallow_clone());
            }
            if POOL_AFTER.contains(&i) || i == 12 {
                x = x.max_pool2d([2, 2], [2, 2], [0, 0], [1, 1], false);
            }
        }
        out.push(x);
        out
    }
}

/// How the encoder is built.
#[derive(Debug)]
enum Body {
    /// A stem then four stages of residual blocks.
    Residual {
        stem: Box<ConvBn>,
        /// ResNet's 3x3 stride-2 max pool after the stem.
        stem_pool: bool,
        stages: Vec<Vec<Residual>>,
    },
    /// The VGG16 convolutions.
    Vgg(VggStack),
}

/// The appearance encoder Phi. The M V images of M frame sets `[M V, 3, H, W]` (floats in
/// [0, 1]) -> a feature pyramid of four levels `[M V, widths[i], H/s, W/s]` at strides s = 4,
/// 8, 16, 32, finest first; the geometry head reads all four, the decoder the deepest
/// (F = `widths[3]` channels).
#[derive(Debug)]
pub struct Encoder {
    body: Body,
    widths: [usize; 4],
    /// Input pixel (x = y) at the centre of the receptive field of stride-4 feature 0.
    stride4_centre: f64,
}

impl Encoder {
    /// Builds the encoder `config` describes under `vs` (randomly initialized, or from the
    /// embedded ImageNet weights for VGG16).
    pub fn new(vs: &nn::Path, config: &EncoderConfig) -> Result<Self, ModelError> {
        Ok(match config {
            EncoderConfig::Vgg16 { frozen_blocks } => Encoder {
                body: Body::Vgg(VggStack::new(vs, *frozen_blocks)?),
                widths: [256, 512, 512, 512],
                // Two 2x2 pools: feature i covers input pixels 4i .. 4i + 3.
                stride4_centre: 1.5,
            },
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
                    body: Body::Residual {
                        stem: Box::new(stem),
                        stem_pool: true,
                        stages,
                    },
                    widths: [256, 512, 1024, 2048],
                    // 7x7 / 2 pad 3 then 3x3 / 2 pad 1: feature i is centred on pixel 4i.
                    stride4_centre: 0.0,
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
                    body: Body::Residual {
                        stem: Box::new(stem),
                        stem_pool: false,
                        stages,
                    },
                    widths: [widths[0], widths[1], widths[2], widths[3]],
                    // Two 3x3 / 2 pad 1 convolutions: feature i is centred on pixel 4i.
                    stride4_centre: 0.0,
                }
            }
        })
    }

    /// The input pixel (x and y) on which stride-4 feature 0 is centred (feature i: 4 i plus
    /// this): 1.5 for VGG16 (2x2 pools, the centre of the 4x4 block, the pixel-centre
    /// convention of the unprojection), 0 for the strided 3x3 / 7x7 convolutions of ResNet
    /// and the small encoder (the head shifts its maps by the difference).
    pub fn stride4_centre(&self) -> f64 {
        self.stride4_centre
    }

    /// Every batch norm (none in VGG16).
    pub(crate) fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        match &self.body {
            Body::Residual { stem, stages, .. } => std::iter::once(&stem.bn)
                .chain(stages.iter().flatten().flat_map(Residual::batch_norms))
                .collect(),
            Body::Vgg(_) => Vec::new(),
        }
    }

    /// Channel widths of the pyramid levels (strides 4, 8, 16, 32).
    pub fn widths(&self) -> [usize; 4] {
        self.widths
    }

    /// Images `[M, 3, H, W]` -> features at strides 4, 8, 16, 32 (`[M, widths[i], H/s, W/s]`).
    pub fn forward_t(&self, images: &Tensor, train: bool) -> Vec<Tensor> {
        let (stem, stem_pool, stages) = match &self.body {
            Body::Vgg(vgg) => return vgg.forward(images),
            Body::Residual {
                stem,
                stem_pool,
                stages,
            } => (stem, *stem_pool, stages),
        };
        let mut x = stem.forward_t(images, train);
        if stem_pool {
            x = x.max_pool2d([3, 3], [2, 2], [1, 1], [1, 1], false);
        }
        stages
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
