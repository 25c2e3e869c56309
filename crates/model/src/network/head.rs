//! Geometry head Psi: a GlobalNet-style feature pyramid (lateral 1x1 convolutions, top-down
//! bilinear upsampling and sums) decoded to C raw heatmap channels at 1/4 of the input.

use crate::bench::flops;
use crate::network::encoder::ConvBn;
use tch::nn::{self, ModuleT};
use tch::Tensor;

/// The geometry head Psi: the encoder pyramid of the M V images of M frame sets (finest
/// first, `[M V, widths[i], H/s, W/s]` at strides s = 4, 8, 16, 32) -> raw heatmaps
/// `[M V, C, H/4, W/4]`, which `crate::volume::unproject` lifts into the cube.
#[derive(Debug)]
pub struct GeometryHead {
    laterals: Vec<ConvBn>,
    smooth: ConvBn,
    out: nn::Conv2D,
}

impl GeometryHead {
    /// Pyramid of `widths` (strides 4..32) -> `channels` heatmaps through a `width`-wide FPN.
    pub fn new(vs: &nn::Path, widths: [usize; 4], width: usize, channels: usize) -> Self {
        let laterals = widths
            .iter()
            .enumerate()
            .map(|(i, &w)| ConvBn::new(&(vs / format!("lateral{i}")), w, width, 1, 1, false))
            .collect();
        let out_config = nn::ConvConfig {
            padding: 1,
            ..Default::default()
        };
        GeometryHead {
            laterals,
            smooth: ConvBn::new(&(vs / "smooth"), width, width, 3, 1, true),
            out: nn::conv2d(vs / "out", width as i64, channels as i64, 3, out_config),
        }
    }

    /// Pyramid (finest first, `[M, widths[i], H/s, W/s]`) -> heatmaps `[M, C, H/4, W/4]`.
    pub fn forward_t(&self, pyramid: &[Tensor], train: bool) -> Tensor {
        let mut top: Option<Tensor> = None;
        for (feature, lateral) in pyramid.iter().zip(&self.laterals).rev() {
            let here = lateral.forward_t(feature, train);
            let size = feature.size();
            top = Some(match top {
                Some(coarse) => {
                    here + coarse.upsample_bilinear2d([size[2], size[3]], false, None, None)
                }
                None => here,
            });
        }
        let finest = top.expect("the pyramid has four levels");
        flops::apply(&self.smooth.forward_t(&finest, train), &self.out)
    }
}
