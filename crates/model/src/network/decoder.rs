//! Reconstruction decoder psi: from the deepest appearance features of frame t, five blocks
//! that each take the keypoint drawings of t and t+k at the block's input resolution
//! (input/32 .. input/2), upsample 2x bilinearly and run 3x3 conv + batch norm + ReLU layers
//! (after the upsampling, as the paper and the authors, or before it, the lighter `fast`
//! layout), then an output convolution to the predicted one-channel spatiotemporal difference
//! at input size.
//!
//! One output channel, not the authors' three: the target (the SSIM structure map, averaged
//! over colour channels) is one channel, which the authors repeat three times; a three-channel
//! prediction can only add error in the two extra channels. The perceptual loss feeds the
//! one-channel map to VGG exactly as the authors' repeated map (`vgg16`).

use crate::flops;
use crate::network::encoder::ConvBn;
use preset::model::{DecoderLayout, DecoderOrder};
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// The reconstruction decoder psi: the deepest encoder features of the N V images at t,
/// `[N V, F, H/32, W/32]`, and the keypoint drawings of t and t + k side by side at five
/// scales, `[N V, 2 E, H/32 * 2^i, W/32 * 2^i]` for i = 0..4, -> the predicted
/// spatiotemporal difference `[N V, 1, H, W]`.
#[derive(Debug)]
pub struct Decoder {
    blocks: Vec<Vec<ConvBn>>,
    order: DecoderOrder,
    out: nn::Conv2D,
}

impl Decoder {
    /// `features` channels of the deepest encoder level, `drawing` channels per scale (both
    /// times together), one block per entry of `widths`, laid out as `layout`, convolution
    /// weights from `init`.
    pub fn new(
        vs: &nn::Path,
        features: usize,
        drawing: usize,
        widths: &[usize],
        layout: &DecoderLayout,
        init: nn::Init,
    ) -> Self {
        let mut in_c = features;
        let blocks = widths
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let block = (0..layout.convs)
                    .map(|k| {
                        // The first layer keeps the old path, so older checkpoints still load.
                        let path = if k == 0 {
                            vs / format!("block{i}")
                        } else {
                            vs / format!("block{i}_{k}")
                        };
                        let a = if k == 0 { in_c + drawing } else { w };
                        ConvBn::with_init(&path, a, w, 3, 1, true, init)
                    })
                    .collect();
                in_c = w;
                block
            })
            .collect();
        let config = nn::ConvConfig {
            padding: (layout.output_kernel / 2) as i64,
            ws_init: init,
            ..Default::default()
        };
        Decoder {
            blocks,
            order: layout.order,
            out: nn::conv2d(
                vs / "out",
                in_c as i64,
                1,
                layout.output_kernel as i64,
                config,
            ),
        }
    }

    /// Every batch norm.
    pub(crate) fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        self.blocks
            .iter()
            .flatten()
            .map(|layer| &layer.bn)
            .collect()
    }

    /// `features` `[M, F, H/32, W/32]`, `drawings[i]` `[M, E, H/32 * 2^i, W/32 * 2^i]`
    /// -> `[M, 1, H, W]`.
    pub fn forward_t(&self, features: &Tensor, drawings: &[Tensor], train: bool) -> Tensor {
        let convolve = |x: Tensor, block: &[ConvBn]| {
            block.iter().fold(x, |x, layer| layer.forward_t(&x, train))
        };
        let upsample = |y: Tensor| {
            let size = y.size();
            y.upsample_bilinear2d([2 * size[2], 2 * size[3]], false, None, None)
        };
        let x = self.blocks.iter().zip(drawings).fold(
            features.shallow_clone(),
            |x, (block, drawing)| {
                let joined = Tensor::cat(&[&x, drawing], 1);
                match self.order {
                    DecoderOrder::ConvThenUpsample => upsample(convolve(joined, block)),
                    DecoderOrder::UpsampleThenConv => convolve(upsample(joined), block),
                }
            },
        );
        flops::apply(&x, &self.out)
    }
}
