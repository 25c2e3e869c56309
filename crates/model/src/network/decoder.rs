//! Reconstruction decoder psi: from the deepest appearance features of frame t, five
//! conv blocks (3x3 conv, batch norm, ReLU), each fed the keypoint drawings of t and t+k at
//! its resolution (input/32 .. input/2) and followed by a 2x bilinear upsampling, then a
//! 3x3 convolution to the predicted one-channel spatiotemporal difference at input size.

use crate::bench::flops;
use crate::network::encoder::ConvBn;
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// The reconstruction decoder psi: the deepest encoder features of the N V images at t,
/// `[N V, F, H/32, W/32]`, and the keypoint drawings of t and t + k side by side at five
/// scales, `[N V, 2 E, H/32 * 2^i, W/32 * 2^i]` for i = 0..4, -> the predicted
/// spatiotemporal difference `[N V, 1, H, W]`.
#[derive(Debug)]
pub struct Decoder {
    blocks: Vec<ConvBn>,
    out: nn::Conv2D,
}

impl Decoder {
    /// `features` channels of the deepest encoder level, `drawing` channels per scale (both
    /// times together), one block per entry of `widths`.
    pub fn new(vs: &nn::Path, features: usize, drawing: usize, widths: &[usize]) -> Self {
        let mut in_c = features;
        let blocks = widths
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let block = ConvBn::new(&(vs / format!("block{i}")), in_c + drawing, w, 3, 1, true);
                in_c = w;
                block
            })
            .collect();
        let config = nn::ConvConfig {
            padding: 1,
            ..Default::default()
        };
        Decoder {
            blocks,
            out: nn::conv2d(vs / "out", in_c as i64, 1, 3, config),
        }
    }

    /// `features` `[M, F, H/32, W/32]`, `drawings[i]` `[M, E, H/32 * 2^i, W/32 * 2^i]`
    /// -> `[M, 1, H, W]`.
    pub fn forward_t(&self, features: &Tensor, drawings: &[Tensor], train: bool) -> Tensor {
        let x = self.blocks.iter().zip(drawings).fold(
            features.shallow_clone(),
            |x, (block, drawing)| {
                let y = block.forward_t(&Tensor::cat(&[&x, drawing], 1), train);
                let size = y.size();
                y.upsample_bilinear2d([2 * size[2], 2 * size[3]], false, None, None)
            },
        );
        flops::apply(&x, &self.out)
    }
}
