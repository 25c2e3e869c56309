//! Configuration of the network: the `[model]` table of a preset.

use crate::ModelError;
use serde::{Deserialize, Serialize};

/// Appearance encoder Phi. Both produce a feature pyramid at strides 4, 8, 16, 32.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EncoderConfig {
    /// ResNet-50 (bottleneck blocks 3, 4, 6, 3; pyramid widths 256, 512, 1024, 2048),
    /// randomly initialized (no ImageNet ResNet weights ship offline).
    Resnet50 {},
    /// A small residual CNN: a stride-2 stem then one stride-2 stage per entry of `widths`
    /// (4 entries: the pyramid widths), `blocks` basic residual blocks per stage.
    Small {
        /// Output channels of the four stages (the pyramid widths), finest first.
        widths: Vec<usize>,
        /// Basic residual blocks per stage (at least 1 is built).
        blocks: Vec<usize>,
    },
}

/// What the keypoints are drawn as for the reconstruction decoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bottleneck {
    /// Edge maps of all keypoint pairs, weighted by learned per-pair weights (the method).
    Edge,
    /// One Gaussian blob per keypoint (the ablation).
    Point,
}

/// The volume-to-volume network rho.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct V2vConfig {
    /// Kernel side of the first 3D convolution (7 in V2V-PoseNet).
    pub front_kernel: usize,
    /// Output channels of that first convolution, followed by a residual block to
    /// `widths[0]` (V2V-PoseNet: 16); absent: `widths[0]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_width: Option<usize>,
    /// Channel widths per resolution level, finest first; one max-pool between levels.
    pub widths: Vec<usize>,
    /// Training keeps no activations of the unprojection, view aggregation and V2V: they
    /// are recomputed stage by stage in the backward pass (one more forward of those
    /// stages per step, for about 1.5 GB less at the paper's 64^3 cube).
    #[serde(default)]
    pub recompute: bool,
}

/// Where the reconstruction cube is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CubeMode {
    /// One fixed cube for the whole recording, the scene's (the paper's room cube).
    #[default]
    Room,
    /// A cube of the scene's subject side centred on the subject at every frame (the
    /// label-free localiser's track), each view cropped around the cube's projection.
    Subject,
}

/// The whole network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Side of the square network input in pixels (a multiple of 32).
    pub input_size: u32,
    /// The appearance encoder.
    pub encoder: EncoderConfig,
    /// Width of the feature-pyramid (GlobalNet) geometry head.
    pub head_width: usize,
    /// Heatmap channels C at 1/4 of the input resolution.
    pub heatmap_channels: usize,
    /// Voxels per cube side B.
    pub volume_side: usize,
    /// Where the cube is: fixed in the room, or following the subject.
    #[serde(default)]
    pub cube: CubeMode,
    /// Keypoints J.
    pub keypoints: usize,
    /// The volume-to-volume network.
    pub v2v: V2vConfig,
    /// Multiplier of the 3D heatmap logits before the soft-argmax softmax (fixed).
    pub softargmax_multiplier: f64,
    /// What the projected keypoints are drawn as for the decoder.
    pub bottleneck: Bottleneck,
    /// Gaussian variance of the drawn edges / blobs per decoder block, coarsest first, in
    /// normalized [-1, 1] image units (5 entries: drawn at input/32 .. input/2).
    pub edge_variances: Vec<f64>,
    /// Output channels of the 5 reconstruction-decoder blocks, coarsest first.
    pub decoder_widths: Vec<usize>,
}

/// Number of decoder blocks: the encoder's deepest features are at 1/32 of the input.
pub const DECODER_BLOCKS: usize = 5;

impl ModelConfig {
    /// Checks the sizes fit together.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |m: String| Err(ModelError::Config(m));
        if self.input_size == 0 || !self.input_size.is_multiple_of(32) {
            return bad(format!(
                "input_size {} is not a positive multiple of 32",
                self.input_size
            ));
        }
        if let EncoderConfig::Small { widths, blocks } = &self.encoder {
            if widths.len() != 4 || blocks.len() != 4 || widths.contains(&0) {
                return bad("encoder.small needs 4 non-zero widths and 4 block counts".into());
            }
        }
        if self.keypoints < 2 && self.bottleneck == Bottleneck::Edge {
            return bad("the edge bottleneck needs at least 2 keypoints".into());
        }
        if self.heatmap_channels == 0 || self.head_width == 0 || self.keypoints == 0 {
            return bad("head_width, heatmap_channels and keypoints must be > 0".into());
        }
        let levels = self.v2v.widths.len();
        if levels == 0 || !self.volume_side.is_multiple_of(1 << (levels - 1)) {
            return bad(format!(
                "volume_side {} must be divisible by 2^(levels - 1) for {levels} V2V levels",
                self.volume_side
            ));
        }
        if self.v2v.front_width == Some(0) {
            return bad("v2v.front_width must be > 0".into());
        }
        if self.v2v.front_kernel.is_multiple_of(2) {
            return bad("v2v.front_kernel must be odd".into());
        }
        if self.edge_variances.len() != DECODER_BLOCKS
            || self.decoder_widths.len() != DECODER_BLOCKS
        {
            return bad(format!(
                "edge_variances and decoder_widths need {DECODER_BLOCKS} entries"
            ));
        }
        if self.edge_variances.iter().any(|&v| !positive(v)) {
            return bad("edge_variances must be positive".into());
        }
        Ok(())
    }

    /// Number of keypoint pairs P = J (J - 1) / 2.
    pub fn pairs(&self) -> usize {
        self.keypoints * (self.keypoints - 1) / 2
    }
}

/// True for a number > 0 (false for NaN).
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}
