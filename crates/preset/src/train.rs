//! The `[train]` table of a preset: the training loop's hyper-parameters, its two optimizers,
//! the frame gap of a pair, and the ranges of the augmentations (ours, not the paper's).

use serde::{Deserialize, Serialize};

/// How far apart the two frames of a training pair are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FrameGap {
    /// A fixed number of frames.
    Frames(u32),
    /// A duration, converted with the dataset's frame rate (rounded, at least 1 frame).
    Seconds(f64),
    /// The gap the dataset recommends (`frame_gap = "dataset"`).
    Dataset,
}

impl FrameGap {
    /// The gap in frames for a recording at `fps` frames per second whose dataset
    /// recommends `dataset_gap` frames.
    pub fn frames(&self, fps: f64, dataset_gap: usize) -> usize {
        match *self {
            FrameGap::Frames(frames) => frames as usize,
            FrameGap::Seconds(seconds) => (seconds * fps).round() as usize,
            FrameGap::Dataset => dataset_gap,
        }
        .max(1)
    }
}

/// Which update rule an optimizer applies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// SGD with (heavy-ball) momentum and L2 weight decay, as PyTorch's `optim.SGD`.
    Sgd,
    /// Adam with L2 weight decay, as PyTorch's `optim.Adam`.
    Adam,
}

/// One optimizer's hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerConfig {
    /// The update rule.
    pub kind: OptimizerKind,
    /// Learning rate (> 0).
    pub lr: f64,
    /// SGD momentum (ignored by Adam).
    pub momentum: f64,
    /// L2 weight decay, added to the gradient as `weight_decay * parameter`.
    pub weight_decay: f64,
    /// Adam's (beta1, beta2) (ignored by SGD).
    pub betas: [f64; 2],
    /// Adam's epsilon (ignored by SGD).
    pub eps: f64,
}

/// `train.clip_edges` of a configuration that does not name it: what every run did before
/// the option existed.
fn clip_edges_before() -> bool {
    true
}

/// An optional number written as the number or as the string `"none"` (TOML has no null,
/// and an option every preset names can be changed with `--set`).
mod none_or_number {
    use serde::{Deserialize, Deserializer, Serializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Written {
        Number(f64),
        Word(String),
    }

    pub fn serialize<S: Serializer>(value: &Option<f64>, out: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(number) => out.serialize_f64(*number),
            None => out.serialize_str("none"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(input: D) -> Result<Option<f64>, D::Error> {
        match Written::deserialize(input)? {
            Written::Number(number) => Ok(Some(number)),
            Written::Word(word) if word == "none" => Ok(None),
            Written::Word(word) => Err(serde::de::Error::custom(format!(
                "expected a number or \"none\", found \"{word}\""
            ))),
        }
    }
}

/// Hyper-parameters of the training loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Seeds weight initialization and pair sampling.
    pub seed: u64,
    /// Total optimizer steps.
    pub steps: u64,
    /// Multi-view samples (frame pairs) per step.
    pub batch_size: usize,
    /// Distance between the frames t and t+k of a pair.
    pub frame_gap: FrameGap,
    /// Separation and length losses start after this many epochs (epoch = one pass over
    /// the training pairs).
    pub constraints_after_epochs: f64,
    /// Largest total gradient L2 norm; larger gradients are scaled down to it.
    pub grad_clip: f64,
    /// Whether the edge weights' gradients count in the clipped norm (and are scaled with
    /// it). The authors clip the network alone (`false`); runs from before this option
    /// clipped both.
    #[serde(default = "clip_edges_before")]
    pub clip_edges: bool,
    /// Floor, as a raw weight, under each keypoint's strongest edge, restored after every
    /// edge update: when all the edges of a keypoint have faded below it, its strongest one
    /// is raised back to it, so the keypoint stays drawn in the bottleneck and the
    /// reconstruction keeps pulling it (ours, not the paper's). `"none"` (written so in the
    /// TOML, and what runs from before this option get): no floor, as in the paper.
    #[serde(default, with = "none_or_number")]
    pub strongest_edge_floor: Option<f64>,
    /// A checkpoint every this many steps (and always at the end).
    pub checkpoint_every: u64,
    /// The label-free stopping rule (`train --steps auto`; ours): at every checkpoint the
    /// keypoints of a fixed probe of training frame sets are predicted, and training ends
    /// early, `final.*` written, once the change since the previous checkpoint that no
    /// affine map of the earlier keypoints explains stays below this share of their spread
    /// (in %) at two checkpoints in a row with the constraints on; `steps` stays the most it
    /// trains. 0 (the default, and what runs from before this
    /// option get): off.
    #[serde(default)]
    pub settle_percent: f64,
    /// Optimizer of the network weights.
    pub optimizer: OptimizerConfig,
    /// Optimizer of the learned edge weights (the "edges" sub-path).
    pub edge_optimizer: OptimizerConfig,
    /// Colour augmentation of the training pairs (ours, not the paper's; all 0: off, and
    /// what runs from before this option get).
    #[serde(default)]
    pub colour_jitter: ColourJitter,
    /// Zoom augmentation (ours, not the paper's; `model.cube = "subject"` only): at each step
    /// the subject's cube shrinks by a factor drawn from [1, 1 + `zoom_in`], so the subject
    /// looks larger in the cube and the views. 0 (the default, and what runs from before this
    /// option get): off.
    #[serde(default)]
    pub zoom_in: f64,
    /// Joint refinement of the cameras (the paper's future work; ours): off (the default,
    /// and what runs from before this option get) uses the calibration as given.
    #[serde(default)]
    pub cameras: CameraRefinement,
}

/// Learned corrections of the calibration: every camera but the first (which fixes the
/// gauge) gets a small rotation about its own centre and a shift of that centre, trained
/// with the network by the same losses, with a Gaussian prior towards no change.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraRefinement {
    /// Whether the corrections are learned (false: the calibration is used as given).
    pub refine: bool,
    /// The rotation prior's standard deviation, degrees.
    pub rotation_prior_deg: f64,
    /// The shift prior's standard deviation, as a share of the scene's cube side.
    pub shift_prior: f64,
    /// Weight of the prior, `weight / 2` times the sum of the squared corrections in units of
    /// their standard deviations, added to the loss.
    pub prior_weight: f64,
    /// Adam's learning rate on the corrections in those units.
    pub lr: f64,
}

impl Default for CameraRefinement {
    fn default() -> Self {
        CameraRefinement {
            refine: false,
            rotation_prior_deg: 1.0,
            shift_prior: 0.02,
            prior_weight: 0.01,
            lr: 0.01,
        }
    }
}

impl CameraRefinement {
    /// The problem with the settings, if any.
    pub fn problem(&self) -> Option<&'static str> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(self.rotation_prior_deg) && positive(self.shift_prior) && positive(self.lr)) {
            return Some(
                "train.cameras: rotation_prior_deg, shift_prior and lr must be positive numbers",
            );
        }
        if !(self.prior_weight.is_finite() && self.prior_weight >= 0.0) {
            return Some("train.cameras.prior_weight must be a number >= 0");
        }
        None
    }
}

/// How far each colour property may be changed; every field 0 (the default, and what runs
/// from before this option get) leaves the frames as they are.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColourJitter {
    /// Brightness factor drawn from [1 - b, 1 + b], multiplying every channel.
    pub brightness: f64,
    /// Contrast factor drawn from [1 - c, 1 + c], about mid-grey (0.5).
    pub contrast: f64,
    /// Saturation factor drawn from [1 - s, 1 + s], about each pixel's luma (BT.601).
    pub saturation: f64,
    /// Hue rotation about the grey axis drawn from [-h, h] turns (0.5: any hue).
    pub hue: f64,
}

impl ColourJitter {
    /// Whether every range is 0 (frames unchanged).
    pub fn is_off(&self) -> bool {
        self.brightness == 0.0 && self.contrast == 0.0 && self.saturation == 0.0 && self.hue == 0.0
    }

    /// The problem with the ranges, if any: factors must stay positive, hue within half a turn.
    pub fn problem(&self) -> Option<&'static str> {
        let factor = |x: f64| (0.0..1.0).contains(&x);
        if !(factor(self.brightness) && factor(self.contrast) && factor(self.saturation)) {
            return Some(
                "train.colour_jitter: brightness, contrast and saturation must be in [0, 1)",
            );
        }
        if !(0.0..=0.5).contains(&self.hue) {
            return Some("train.colour_jitter.hue must be in [0, 0.5] (turns)");
        }
        None
    }
}

/// The problem with a zoom range, if any.
pub fn zoom_problem(zoom_in: f64) -> Option<&'static str> {
    (!(0.0..=1.0).contains(&zoom_in)).then_some("train.zoom_in must be in [0, 1]")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_ranges_keep_factors_positive_and_hue_within_half_a_turn() {
        let jitter = ColourJitter {
            brightness: 0.3,
            contrast: 0.2,
            saturation: 0.4,
            hue: 0.05,
        };
        assert!(jitter.problem().is_none() && !jitter.is_off());
        let off = ColourJitter::default();
        assert!(off.is_off() && off.problem().is_none());
        let bad = ColourJitter {
            hue: 0.7,
            ..jitter.clone()
        };
        assert!(bad.problem().unwrap().contains("hue"));
        let bad = ColourJitter {
            brightness: 1.0,
            ..jitter
        };
        assert!(bad.problem().unwrap().contains("brightness"));
    }

    #[test]
    fn a_zoom_range_is_within_zero_and_one() {
        assert!(zoom_problem(0.3).is_none());
        assert!(
            zoom_problem(-0.1).is_some()
                && zoom_problem(1.5).is_some()
                && zoom_problem(f64::NAN).is_some()
        );
    }
}
