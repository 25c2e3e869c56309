//! Configuration of the losses: the `[loss]` table of a preset.

use crate::model::positive;
use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// How the structure maps enter the perceptual loss's VGG16.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VggInput {
    /// ImageNet mean/std normalized, as the network was trained.
    #[default]
    Imagenet,
    /// As they are (values in [0, 2]), as the authors feed their VGG19; their 1/scale
    /// weights are for features of this input.
    Raw,
}

/// The foreground the silhouette loss measures keypoints against, per view and frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SilhouetteRegion {
    /// Every foreground region: the subject with whatever else moves (bedding, a hand, a
    /// reflection).
    #[default]
    All,
    /// The largest connected region only, the one the localiser takes for the subject.
    Subject,
}

/// How each reconstruction term (the pixel MSE and each VGG layer's) is scaled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptualScaling {
    /// The term times its weight: `l w`.
    #[default]
    Fixed,
    /// As the authors' code does it: the term divided by a mix of its fixed scale `s = 1 / w`
    /// and itself, `l / (0.99 s + 0.01 l)`, the denominator's `l` in the graph. About `l w`
    /// while `l` is near `s`; bounded by 100 however large `l` grows, so one badly
    /// reconstructed layer cannot dominate the others early in training.
    Authors,
}

/// `forward_share`'s default: all travel head first, the loss as it was first written.
fn all_travel_forward() -> f64 {
    1.0
}

/// The baselines' weights' default (the paper gives none).
fn unit_weight() -> f64 {
    1.0
}

/// Weights and shapes of the losses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// VGG16 layers of the perceptual loss, among relu1_2, relu2_2, relu3_2, relu3_3,
    /// relu4_2, relu4_3, relu5_2, relu5_3.
    pub perceptual_layers: Vec<String>,
    /// What the loss's VGG16 sees (absent: `imagenet`).
    #[serde(default)]
    pub vgg_input: VggInput,
    /// Weight of each layer's feature MSE (the authors' 1 / fixed scale), same order.
    pub perceptual_weights: Vec<f64>,
    /// Weight of the pixel MSE between target and reconstruction.
    pub pixel_weight: f64,
    /// How those weights scale their terms (absent: `fixed`).
    #[serde(default)]
    pub perceptual_scaling: PerceptualScaling,
    /// Weight w_s of the separation loss.
    pub w_sep: f64,
    /// sigma_s of the separation loss, cube-normalized units ([-1, 1] over the cube).
    pub sigma_sep: f64,
    /// Weight w_r of the length loss.
    pub w_len: f64,
    /// Weight of the silhouette loss (ours; 0: off, as in the paper): each drawn keypoint's
    /// distance to the subject's silhouette in its views, on from the first step (absent:
    /// 0).
    #[serde(default)]
    pub w_silhouette: f64,
    /// Weight of the forward-motion loss (ours; 0: off, as in the paper): the keypoints that
    /// lead the subject's travel should lead it whichever way the subject faces, on with the
    /// constraints (absent: 0).
    #[serde(default)]
    pub w_forward: f64,
    /// The share of the subject's travel the forward-motion loss expects to be head first, in
    /// (0.5, 1] (absent: 1). At 1 a frame pair that leads with the convention's back is taken
    /// for one turned end for end and pushed round however clearly it disagrees; below 1 it
    /// may be the subject backing up, so the clearer its disagreement the less it pulls (its
    /// cost never exceeds -ln(1 - share)).
    #[serde(default = "all_travel_forward")]
    pub forward_share: f64,
    /// Weight w_p of the reconstruction from the reprojected keypoints, with the triangulation
    /// lifting only (the one from the detected keypoints has weight 1), on with the
    /// constraints (absent: 1).
    #[serde(default = "unit_weight")]
    pub w_projrecon: f64,
    /// Weight w_r of the reprojection error (normalized image units, mean over keypoints,
    /// views and frames), with the triangulation lifting only, on with the constraints
    /// (absent: 1).
    #[serde(default = "unit_weight")]
    pub w_reproj: f64,
    /// Weight of the depth lifting's multi-view consistency (the mean squared distance of each
    /// view's 3D keypoint from their weighted mean, cube-normalized units), on with the
    /// constraints (absent: 1).
    #[serde(default = "unit_weight")]
    pub w_consistency: f64,
    /// What the silhouette loss measures each keypoint's distance to (absent: `all`).
    #[serde(default)]
    pub silhouette_region: SilhouetteRegion,
    /// Momentum of the running average of edge lengths (0.99).
    pub length_momentum: f64,
    /// SSIM Gaussian window side in pixels (11; odd).
    pub ssim_window: usize,
    /// SSIM Gaussian window sigma in pixels (1.5).
    pub ssim_sigma: f64,
    /// Sigma of the Gaussian blur of the structure map (1).
    pub blur_sigma: f64,
}

impl LossConfig {
    /// Checks layers and weights pair up and the numbers make sense.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError(m));
        if self.perceptual_layers.len() != self.perceptual_weights.len() {
            return bad("perceptual_layers and perceptual_weights differ in length".into());
        }
        let mut weights = self.perceptual_weights.iter().chain([&self.pixel_weight]);
        if weights.any(|w| !(*w >= 0.0 && w.is_finite())) {
            return bad("perceptual_weights and pixel_weight must be finite and >= 0".into());
        }
        if let Some(l) = self
            .perceptual_layers
            .iter()
            .find(|l| tap_index(l).is_none())
        {
            return bad(format!("unknown perceptual layer '{l}'"));
        }
        if self.ssim_window.is_multiple_of(2)
            || !positive(self.ssim_sigma)
            || !positive(self.blur_sigma)
        {
            return bad("ssim_window must be odd and the sigmas positive".into());
        }
        for (name, weight) in [
            ("w_silhouette", self.w_silhouette),
            ("w_forward", self.w_forward),
            ("w_projrecon", self.w_projrecon),
            ("w_reproj", self.w_reproj),
            ("w_consistency", self.w_consistency),
        ] {
            if !(weight >= 0.0 && weight.is_finite()) {
                return bad(format!("{name} must be a finite number >= 0, got {weight}"));
            }
        }
        if !(self.forward_share > 0.5 && self.forward_share <= 1.0) {
            return bad(format!(
                "forward_share must be in (0.5, 1] (the share of travel that is head first), \
                 got {}",
                self.forward_share
            ));
        }
        if !positive(self.sigma_sep) || !(0.0..1.0).contains(&self.length_momentum) {
            return bad("sigma_sep must be > 0 and length_momentum in [0, 1)".into());
        }
        Ok(())
    }
}

/// The VGG16 features a perceptual loss may read (`perceptual_layers`), each with the index of
/// the convolution (of VGG16's 13, conv1_1 .. conv5_3) whose ReLU it is.
pub const PERCEPTUAL_TAPS: [(&str, usize); 8] = [
    ("relu1_2", 1),
    ("relu2_2", 3),
    ("relu3_2", 5),
    ("relu3_3", 6),
    ("relu4_2", 8),
    ("relu4_3", 9),
    ("relu5_2", 11),
    ("relu5_3", 12),
];

/// Index of the conv layer a tap name reads, `None` for an unknown name.
pub fn tap_index(name: &str) -> Option<usize> {
    PERCEPTUAL_TAPS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, i)| i)
}
