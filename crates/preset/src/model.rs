//! Configuration of the network: the `[model]` table of a preset.

use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// Appearance encoder Phi. All produce a feature pyramid at strides 4, 8, 16, 32.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EncoderConfig {
    /// ResNet-50 (bottleneck blocks 3, 4, 6, 3; pyramid widths 256, 512, 1024, 2048),
    /// randomly initialized (no ImageNet ResNet weights ship offline).
    Resnet50 {},
    /// The 13 ImageNet VGG16 convolutions the perceptual loss embeds, as trainable variables
    /// started from those weights; the pyramid is relu3_3 (256 channels, stride 4), relu4_3
    /// (512, stride 8), relu5_3 (512, stride 16) and its 2x2 max pool (512, stride 32).
    /// Inputs are ImageNet-normalized inside, like the loss's.
    Vgg16 {
        /// VGG blocks (of 5: conv1_x .. conv5_x) kept frozen at their ImageNet values,
        /// finest first: 0 fine-tunes every convolution (the default), 5 freezes the encoder.
        /// Frozen blocks below the first trained one also cost no backward pass.
        #[serde(default)]
        frozen_blocks: usize,
    },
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
    /// One Gaussian blob per keypoint, and no skeleton: no edge weights, no length
    /// constraint between keypoints (the ablation).
    Point,
}

/// How each view's heatmaps become 3D keypoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Lifting {
    /// Heatmaps unprojected into the cube, aggregated over views, the V2V and a 3D
    /// soft-argmax (the method).
    #[default]
    Volume,
    /// The paper's triangulation baseline (Triang.+Reproj., its supplement): J heatmaps per
    /// view (`heatmap_channels = keypoints`), a 2D spatial softmax to one point per keypoint
    /// and view, and a differentiable DLT across views; the decoder reconstructs from the
    /// detected and from the reprojected points. No V2V is built.
    Triangulation,
    /// The paper's depth-map baseline (its supplement): J heatmaps and one depth map per view
    /// (`heatmap_channels = keypoints + 1`); each keypoint's expected image position and depth
    /// under its heatmap, unprojected in each view, and averaged over the views weighted by
    /// each heatmap's peak probability; the decoder reconstructs from each view's detections,
    /// and a consistency loss pulls the views' 3D points together. No V2V is built.
    Depth,
}

impl Lifting {
    /// Heatmap channels the head must give for `keypoints` keypoints (`None`: any number,
    /// the volume's).
    pub fn heatmap_channels(self, keypoints: usize) -> Option<usize> {
        match self {
            Lifting::Volume => None,
            Lifting::Triangulation => Some(keypoints),
            Lifting::Depth => Some(keypoints + 1),
        }
    }
}

/// What becomes of a view that cannot carry the subject in a frame set: one whose image is
/// blank (a dropped frame) or that sees none of the cube.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AbsentViews {
    /// Left out of that frame set: no weight in the aggregation over views (or in the
    /// baselines' triangulation and depth average), no keypoints drawn in it, no
    /// reconstruction term.
    #[default]
    LeaveOut,
    /// Kept like any other view (the authors' code; the ablation).
    Keep,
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
    /// Residual blocks after that convolution at the finest level (the first one widens
    /// to `widths[0]`; V2V-PoseNet and the authors: 3; absent: 1).
    #[serde(default = "one")]
    pub front_blocks: usize,
    /// Channel widths per resolution level, finest first; one max-pool between levels.
    pub widths: Vec<usize>,
    /// Residual blocks at the deepest level (the authors: 2, their `mid_res` and
    /// `decoder_res5`; absent: 1).
    #[serde(default = "one")]
    pub middle_blocks: usize,
    /// 1x1x1 convolution + batch norm + ReLU layers before the output convolution (the
    /// authors: 2; absent: 1).
    #[serde(default = "one")]
    pub back_layers: usize,
    /// Training keeps no activations of the unprojection, view aggregation and V2V: the
    /// forward pass keeps only the tensors between V2V's pieces (its front layer, each
    /// front block, the finest level's skip, coarser path and merge, the back layers), and
    /// backward runs the stages again, V2V one piece at a time (one more forward of those
    /// stages per step: at the paper's 256 px and 64^3, 3.7 GiB peak memory against 6.3
    /// when they are kept, for 17 % more FLOPs).
    #[serde(default)]
    pub recompute: bool,
}

fn one() -> usize {
    1
}

/// The geometry head Psi (a feature pyramid over the encoder's four levels).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadKind {
    /// A plain feature pyramid (the `fast` and CPU presets): 1x1 conv + batch norm laterals,
    /// top-down bilinear upsampling and sums, then a 3x3 conv + batch norm + ReLU and a 3x3
    /// conv to C.
    #[default]
    Fpn,
    /// The authors' GlobalNet (from CPN): 1x1 conv + batch norm + ReLU laterals; the top-down
    /// path upsampled 2x then a 1x1 conv + batch norm; at the finest level a 1x1 conv + batch
    /// norm + ReLU and a 1x1 conv to C (without the authors' padding of that 1x1 convolution,
    /// which rings the maps with zeros, and with pixel-centre upsampling, see docs/fidelity.md).
    Globalnet,
}

/// Order of the operations in a reconstruction-decoder block.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecoderOrder {
    /// Concatenate the drawings, convolve at the block's input size, then upsample 2x (ours,
    /// the `fast` decoder: 4x fewer convolution positions).
    #[default]
    ConvThenUpsample,
    /// Concatenate the drawings, upsample 2x, then convolve at the new size (the paper's
    /// table and the authors' code).
    UpsampleThenConv,
}

/// Layout of the reconstruction decoder's blocks and output layer (its widths are
/// `decoder_widths`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecoderLayout {
    /// Where the upsampling sits in a block.
    pub order: DecoderOrder,
    /// 3x3 conv + batch norm + ReLU layers per block (the paper's table: 1, the authors: 2).
    pub convs: usize,
    /// Kernel side of the output convolution to the one-channel prediction (the authors: 1).
    pub output_kernel: usize,
}

impl Default for DecoderLayout {
    fn default() -> Self {
        DecoderLayout {
            order: DecoderOrder::ConvThenUpsample,
            convs: 1,
            output_kernel: 3,
        }
    }
}

/// How the learned per-pair edge weights start (raw values; the drawn weight is their
/// softplus, a pair is active while its raw weight is > 0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EdgeInit {
    /// Every raw weight the same value (1.0: softplus 1.31, every pair active).
    Constant(f64),
    /// Drawn from N(0, 1), as the authors' `torch.randn`: about half the pairs start inactive.
    Normal,
}

impl Default for EdgeInit {
    fn default() -> Self {
        EdgeInit::Constant(1.0)
    }
}

/// How the convolutions of the head, the V2V and the decoder start (batch-norm scales:
/// [`BatchNormScale`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConvInit {
    /// tch's default: Kaiming-uniform over the fan-in (ReLU gain), biases 0.
    #[default]
    Kaiming,
    /// The authors': head and decoder 2D convolutions N(0, 0.01); V2V 3D convolutions and
    /// transposed convolutions Xavier-normal; biases 0. (The encoder keeps Kaiming: the
    /// authors' is ImageNet-pretrained.)
    Authors,
}

/// How batch-norm scales start (shifts always start at 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BatchNormScale {
    /// 1, as in PyTorch: the authors' network.
    #[default]
    One,
    /// Drawn from U(0, 1), tch's default, which the small CPU presets were tuned with before
    /// they moved to 1 (README, the 500 mm arena: what each start does there is not settled).
    Uniform,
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
    /// Training keeps no activations of the encoder and the geometry head: they run without
    /// autograd and again, last, in the backward pass (one more forward of both per step, so
    /// that the step's peak holds the decoder's and the loss's activations but not theirs).
    #[serde(default)]
    pub recompute_encoder: bool,
    /// The geometry head's layout (absent: `fpn`).
    #[serde(default)]
    pub head: HeadKind,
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
    /// How the heatmaps become 3D keypoints (absent: `volume`).
    #[serde(default)]
    pub lifting: Lifting,
    /// What becomes of a view without the subject (absent: `leave_out`).
    #[serde(default)]
    pub absent_views: AbsentViews,
    /// Gaussian variance of the drawn edges / blobs per decoder block, coarsest first, in
    /// normalized [-1, 1] image units (5 entries: drawn at input/32 .. input/2).
    pub edge_variances: Vec<f64>,
    /// Output channels of the 5 reconstruction-decoder blocks, coarsest first.
    pub decoder_widths: Vec<usize>,
    /// Layout of the decoder blocks (absent: one conv before each upsampling, a 3x3 output).
    #[serde(default)]
    pub decoder: DecoderLayout,
    /// Starting raw edge weights (absent: constant 1).
    #[serde(default)]
    pub edge_init: EdgeInit,
    /// Starting convolution weights (absent: tch's Kaiming-uniform).
    #[serde(default)]
    pub conv_init: ConvInit,
    /// Starting batch-norm scales (absent: 1).
    #[serde(default)]
    pub batch_norm_scale: BatchNormScale,
}

/// Number of decoder blocks: the encoder's deepest features are at 1/32 of the input.
pub const DECODER_BLOCKS: usize = 5;

impl ModelConfig {
    /// Checks the sizes fit together.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError(m));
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
        if let EncoderConfig::Vgg16 { frozen_blocks } = &self.encoder {
            if *frozen_blocks > 5 {
                return bad(format!(
                    "encoder.vgg16.frozen_blocks is {frozen_blocks}; VGG16 has 5 blocks"
                ));
            }
        }
        if self.keypoints < 2 && self.bottleneck == Bottleneck::Edge {
            return bad("the edge bottleneck needs at least 2 keypoints".into());
        }
        if self.heatmap_channels == 0 || self.head_width == 0 || self.keypoints == 0 {
            return bad("head_width, heatmap_channels and keypoints must be > 0".into());
        }
        if let Some(needed) = self.lifting.heatmap_channels(self.keypoints) {
            if self.heatmap_channels != needed {
                return bad(format!(
                    "lifting = {:?} needs heatmap_channels = {needed} for {} keypoints (one \
                     heatmap per keypoint, and the depth lifting one depth map), got {}",
                    self.lifting, self.keypoints, self.heatmap_channels
                ));
            }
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
        if self.v2v.front_blocks == 0 || self.v2v.middle_blocks == 0 {
            return bad("v2v.front_blocks and v2v.middle_blocks must be > 0".into());
        }
        if self.decoder.convs == 0 || self.decoder.output_kernel.is_multiple_of(2) {
            return bad("decoder.convs must be > 0 and decoder.output_kernel odd".into());
        }
        if self.decoder_widths.contains(&0) {
            return bad("decoder_widths must be > 0".into());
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

    /// Number of keypoint pairs with a learned edge: P = J (J - 1) / 2 with the edge
    /// bottleneck, none with points (no skeleton, so no edge weights and no length term).
    pub fn pairs(&self) -> usize {
        match self.bottleneck {
            Bottleneck::Edge => self.keypoints * (self.keypoints - 1) / 2,
            Bottleneck::Point => 0,
        }
    }
}

/// True for a number > 0 (false for NaN).
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}
