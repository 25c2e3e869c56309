//! Geometry head Psi: a feature pyramid over the encoder's four levels (lateral 1x1
//! convolutions, top-down bilinear upsampling and sums), decoded to C raw heatmap channels at
//! 1/4 of the input, either the authors' GlobalNet or a plain FPN (see [`HeadKind`]).
//!
//! Heatmap pixel i is read by the unprojection at input pixel 4 i + 1.5 (the centre of its
//! 4 x 4 block: `geometry::pixel`, align_corners = false). Encoders whose stride-4 features are
//! centred elsewhere (ResNet, the small CNN: 4 i) get their maps resampled by the difference,
//! a fixed two-tap bilinear shift per axis, so that features and unprojection agree.

use crate::flops;
use crate::network::encoder::ConvBn;
use preset::model::HeadKind;
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// What the head is built from besides its widths.
#[derive(Clone, Copy, Debug)]
pub struct HeadOptions {
    /// The layout.
    pub kind: HeadKind,
    /// Weights of its 2D convolutions.
    pub init: nn::Init,
    /// Input pixel on which the encoder's stride-4 feature 0 is centred
    /// (`Encoder::stride4_centre`).
    pub stride4_centre: f64,
}

/// The geometry head Psi: the encoder pyramid of the M V images of M frame sets (finest
/// first, `[M V, widths[i], H/s, W/s]` at strides s = 4, 8, 16, 32) -> raw heatmaps
/// `[M V, C, H/4, W/4]`, which `crate::volume::unproject` lifts into the cube.
#[derive(Debug)]
pub struct GeometryHead {
    kind: HeadKind,
    laterals: Vec<ConvBn>,
    /// GlobalNet: the 1x1 conv + batch norm after each 2x upsampling, coarsest first.
    upsamples: Vec<ConvBn>,
    /// FPN: 3x3 conv + BN + ReLU; GlobalNet: 1x1 conv + BN + ReLU.
    smooth: ConvBn,
    out: nn::Conv2D,
    /// Fraction of a heatmap pixel the maps are moved by (0: none).
    shift: f64,
}

impl GeometryHead {
    /// Pyramid of `widths` (strides 4..32) -> `channels` heatmaps through a `width`-wide
    /// pyramid.
    pub fn new(
        vs: &nn::Path,
        widths: [usize; 4],
        width: usize,
        channels: usize,
        options: HeadOptions,
    ) -> Self {
        let init = options.init;
        let global = options.kind == HeadKind::Globalnet;
        let laterals = widths
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let path = vs / format!("lateral{i}");
                ConvBn::with_init(&path, w, width, 1, 1, global, init)
            })
            .collect();
        let upsamples = if global {
            (0..3)
                .map(|i| {
                    let path = vs / format!("upsample{i}");
                    ConvBn::with_init(&path, width, width, 1, 1, false, init)
                })
                .collect()
        } else {
            Vec::new()
        };
        let kernel = if global { 1 } else { 3 };
        let out_config = nn::ConvConfig {
            padding: kernel / 2,
            bias: !global,
            ws_init: init,
            ..Default::default()
        };
        let smooth = ConvBn::with_init(
            &(vs / "smooth"),
            width,
            width,
            kernel as usize,
            1,
            true,
            init,
        );
        GeometryHead {
            kind: options.kind,
            laterals,
            upsamples,
            smooth,
            out: nn::conv2d(
                vs / "out",
                width as i64,
                channels as i64,
                kernel,
                out_config,
            ),
            shift: (1.5 - options.stride4_centre) / 4.0,
        }
    }

    /// Every batch norm.
    pub(crate) fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        self.laterals
            .iter()
            .chain(&self.upsamples)
            .chain([&self.smooth])
            .map(|layer| &layer.bn)
            .collect()
    }

    /// Pyramid (finest first, `[M, widths[i], H/s, W/s]`) -> heatmaps `[M, C, H/4, W/4]`.
    pub fn forward_t(&self, pyramid: &[Tensor], train: bool) -> Tensor {
        let mut top: Option<Tensor> = None;
        let levels = pyramid.iter().zip(&self.laterals).rev().enumerate();
        for (coarse_index, (feature, lateral)) in levels {
            let here = lateral.forward_t(feature, train);
            let size = feature.size();
            top = Some(match top {
                Some(coarse) => {
                    let up = coarse.upsample_bilinear2d([size[2], size[3]], false, None, None);
                    let up = match self.kind {
                        HeadKind::Fpn => up,
                        HeadKind::Globalnet => {
                            self.upsamples[coarse_index - 1].forward_t(&up, train)
                        }
                    };
                    here + up
                }
                None => here,
            });
        }
        let finest = top.expect("the pyramid has four levels");
        let maps = flops::apply(&self.smooth.forward_t(&finest, train), &self.out);
        shift_maps(&maps, self.shift)
    }
}

/// Maps `[M, C, h, w]` resampled at (i + `shift`, j + `shift`) for every pixel (i, j)
/// (bilinear, the last row and column repeated beyond the edge); `shift` in [0, 1).
pub fn shift_maps(maps: &Tensor, shift: f64) -> Tensor {
    if shift == 0.0 {
        return maps.shallow_clone();
    }
    let along = |x: &Tensor, dim: i64| {
        let n = x.size()[dim as usize];
        if n < 2 {
            return x.shallow_clone();
        }
        let next = Tensor::cat(&[x.narrow(dim, 1, n - 1), x.narrow(dim, n - 1, 1)], dim);
        x * (1.0 - shift) + next * shift
    };
    along(&along(maps, 3), 2)
}
