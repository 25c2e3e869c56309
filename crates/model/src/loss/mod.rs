//! Training losses: perceptual (frozen VGG16) + pixel reconstruction of the SSIM structure
//! target summed over views, separation and learned-length constraints in cube-normalized
//! units, the curriculum that switches the constraints on, the triangulation baseline's
//! reconstruction from reprojected keypoints and reprojection error, the depth-map baseline's
//! multi-view consistency, and (ours, optional) the silhouette and forward-motion losses.

pub mod forward;
pub mod silhouette;
pub mod ssim;

use crate::loss::forward::{forward_loss, ForwardAverages};
use crate::loss::silhouette::maps::PairSilhouettes;
use crate::loss::silhouette::silhouette_loss;
use crate::loss::ssim::frame_pair_target;
use crate::network::{Bkind3d, FramePair, KeypointOutput, TrainOutput};
use crate::vgg16::Vgg16;
use crate::ModelError;
use preset::loss::tap_index;
use preset::loss::{LossConfig, PerceptualScaling, VggInput};
use serde::{Deserialize, Serialize};
use tch::{Device, Kind, Tensor};

/// Running average of each pair's 3D length (cube-normalized units), plain numbers with no
/// autograd history; the trainer checkpoints it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LengthAverages {
    /// Average length per pair (meaningful where `seen`).
    pub values: Vec<f64>,
    /// Whether the pair has had a first (active) sample.
    pub seen: Vec<bool>,
}

impl LengthAverages {
    /// No sample yet for `pairs` pairs.
    pub fn new(pairs: usize) -> Self {
        LengthAverages {
            values: vec![0.0; pairs],
            seen: vec![false; pairs],
        }
    }

    /// avg <- momentum avg + (1 - momentum) batch_mean for active pairs (the first sample
    /// sets the average).
    pub fn update(&mut self, batch_means: &[f64], active: &[bool], momentum: f64) {
        for p in 0..self.values.len() {
            if active[p] {
                self.values[p] = if self.seen[p] {
                    momentum * self.values[p] + (1.0 - momentum) * batch_means[p]
                } else {
                    batch_means[p]
                };
                self.seen[p] = true;
            }
        }
    }
}

/// Momentum of the forward-motion loss's running convention (as the lengths' 0.99 in every
/// preset).
const FORWARD_MOMENTUM: f64 = 0.99;

/// What the losses carry from step to step: plain numbers the trainer checkpoints.
#[derive(Clone, Debug, PartialEq)]
pub struct LossState {
    /// Running average of each pair's length.
    pub lengths: LengthAverages,
    /// Running convention of the forward-motion loss.
    pub forward: ForwardAverages,
}

impl LossState {
    /// No sample yet, for `pairs` keypoint pairs and `keypoints` keypoints.
    pub fn new(pairs: usize, keypoints: usize) -> Self {
        LossState {
            lengths: LengthAverages::new(pairs),
            forward: ForwardAverages::new(keypoints),
        }
    }
}

/// The loss terms of one step, each a scalar tensor (`total` carries the gradient).
#[derive(Debug)]
pub struct LossTerms {
    /// What is minimized: `recon` plus `w_silhouette silhouette`, plus `w_len length +
    /// w_sep separation + w_forward forward` (and, with the triangulation lifting,
    /// `w_projrecon projected_recon + w_reproj reprojection`; with the depth lifting,
    /// `w_consistency consistency`) when the constraints are on.
    pub total: Tensor,
    /// perceptual + pixel: the reconstruction from the keypoints (with a baseline's lifting,
    /// from each view's detections).
    pub recon: Tensor,
    /// With the triangulation lifting, the reconstruction (perceptual + pixel) from the
    /// triangulated keypoints reprojected into every view (0 otherwise).
    pub projected_recon: Tensor,
    /// With the triangulation lifting, the mean distance between each view's detection and
    /// the reprojected keypoint (normalized image units; frames t and t + k averaged; 0
    /// otherwise).
    pub reprojection: Tensor,
    /// With the depth lifting, the mean squared distance of each view's 3D keypoint from
    /// their weighted mean (cube-normalized units; frames t and t + k averaged; 0 otherwise).
    pub consistency: Tensor,
    /// Weighted VGG16 feature MSEs between reconstruction and target, summed over views.
    pub perceptual: Tensor,
    /// Weighted pixel MSE between reconstruction and target, summed over views.
    pub pixel: Tensor,
    /// Separation of the keypoints (Gaussian of their pairwise distances, cube-normalized
    /// units). Computed every step for logging, like `length`; in `total` only when the
    /// constraints are on.
    pub separation: Tensor,
    /// Squared deviation of the active edges' 3D lengths from their running averages.
    pub length: Tensor,
    /// Mean distance of the drawn keypoints to the subject's silhouette, frames t and t + k
    /// averaged (0 without silhouettes).
    pub silhouette: Tensor,
    /// Forward-motion loss (see [`forward`]; 0 until the run has a convention). Computed
    /// every step, in `total` only when the constraints are on and `w_forward` > 0.
    pub forward: Tensor,
}

/// The losses with their frozen VGG16.
#[derive(Debug)]
pub struct Losses {
    vgg: Vgg16,
    taps: Vec<usize>,
    config: LossConfig,
}

impl Losses {
    /// Checks `config` and loads the VGG16 weights on `device` (outside any VarStore: they
    /// are neither trained nor checkpointed).
    pub fn new(config: &LossConfig, device: Device) -> Result<Self, ModelError> {
        config.validate()?;
        let mut taps: Vec<usize> = config
            .perceptual_layers
            .iter()
            .filter_map(|l| tap_index(l))
            .collect();
        taps.sort_unstable();
        Ok(Losses {
            vgg: Vgg16::load_with(device, config.vgg_input == VggInput::Imagenet)?,
            taps,
            config: config.clone(),
        })
    }

    /// Loss terms of `out` for frames `[N, V, 3, H, W]` at t and t+k, with the silhouette
    /// term when `silhouettes` are given. The separation and length terms measure the
    /// keypoints in units of the unshrunk cube: `cube_zoom` is the factor the batch's cube was
    /// shrunk by (the zoom augmentation; 1: none). Updates `state` (the lengths of active
    /// pairs and the forward convention, after the losses have used the previous values).
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        &self,
        out: &TrainOutput,
        frames_t: &Tensor,
        frames_tk: &Tensor,
        silhouettes: Option<&PairSilhouettes>,
        constraints_on: bool,
        cube_zoom: f64,
        state: &mut LossState,
    ) -> LossTerms {
        let c = &self.config;
        let target = frame_pair_target(
            frames_t,
            frames_tk,
            c.ssim_window,
            c.ssim_sigma,
            c.blur_sigma,
        );
        let zero = || Tensor::zeros([], (Kind::Float, out.reconstruction.device()));
        let target_features = self.target_features(&target);
        let views = reconstructed_views(out);
        let against = |reconstruction| {
            self.reconstruction_against(reconstruction, &target, &target_features, views.as_ref())
        };
        let (perceptual, pixel, projected_recon, reprojection) = match &out.detected_reconstruction
        {
            None => {
                let (perceptual, pixel) = against(&out.reconstruction);
                (perceptual, pixel, zero(), zero())
            }
            Some(own) => {
                let (perceptual, pixel) = against(own);
                let (p, x) = against(&out.reconstruction);
                let reprojection = (reprojection_error(&out.t) + reprojection_error(&out.tk)) * 0.5;
                (perceptual, pixel, p + x, reprojection)
            }
        };
        let recon = &perceptual + &pixel;
        let points = Tensor::cat(&[&out.t.normalized, &out.tk.normalized], 0) / cube_zoom;
        let consistency = (consistency_loss(&out.t) + consistency_loss(&out.tk))
            * (0.5 / (cube_zoom * cube_zoom));
        let separation = separation_loss(&points, c.sigma_sep);
        let active: Vec<bool> =
            Vec::<f64>::try_from(out.raw_edge_weights.detach().to_kind(Kind::Double))
                .map(|raw| raw.iter().map(|&r| r > 0.0).collect())
                .unwrap_or_else(|_| vec![false; out.pairs.len()]);
        let (length, batch_means) = length_loss(&points, &out.pairs, &active, &state.lengths);
        state
            .lengths
            .update(&batch_means, &active, c.length_momentum);
        let (forward, leads) = forward_loss(
            &out.t.keypoints,
            &out.tk.keypoints,
            &state.forward,
            c.forward_share,
        );
        state.forward.update(&leads, FORWARD_MOMENTUM);
        let silhouette = match silhouettes {
            Some(maps) => {
                (silhouette_loss(&out.t.keypoints_2d, &out.t.drawn, &maps.t)
                    + silhouette_loss(&out.tk.keypoints_2d, &out.tk.drawn, &maps.tk))
                    * 0.5
            }
            None => zero(),
        };
        let data_terms = &recon + &silhouette * c.w_silhouette;
        let total = if constraints_on {
            &data_terms
                + &length * c.w_len
                + &separation * c.w_sep
                + &forward * c.w_forward
                + &projected_recon * c.w_projrecon
                + &reprojection * c.w_reproj
                + &consistency * c.w_consistency
        } else {
            data_terms
        };
        LossTerms {
            total,
            recon,
            projected_recon,
            reprojection,
            consistency,
            perceptual,
            pixel,
            separation,
            length,
            silhouette,
            forward,
        }
    }

    /// One training pass of `net` on `pair`: forward, the loss terms (see
    /// [`Self::compute`]), and their gradients in every parameter.
    pub fn backpropagate(
        &self,
        net: &Bkind3d,
        pair: &FramePair,
        silhouettes: Option<&PairSilhouettes>,
        constraints_on: bool,
        cube_zoom: f64,
        state: &mut LossState,
    ) -> Result<LossTerms, ModelError> {
        let out = net.forward_train(pair)?;
        let terms = self.compute(
            &out,
            pair.t,
            pair.tk,
            silhouettes,
            constraints_on,
            cube_zoom,
            state,
        );
        net.backward(&out, &terms.total);
        Ok(terms)
    }

    /// (perceptual, pixel) between `reconstruction` and `target`, both `[N, V, 1, H, W]`:
    /// per view the weighted MSEs (mean over batch, channels, pixels), summed over views.
    pub fn reconstruction(&self, reconstruction: &Tensor, target: &Tensor) -> (Tensor, Tensor) {
        self.reconstruction_against(reconstruction, target, &self.target_features(target), None)
    }

    /// The frozen VGG16's features of `target` `[N, V, 1, H, W]` at the loss's taps, without
    /// autograd (none when the loss has no perceptual layer).
    fn target_features(&self, target: &Tensor) -> Vec<Tensor> {
        if self.taps.is_empty() {
            return Vec::new();
        }
        let s = target.size();
        let flat = target.reshape([s[0] * s[1], s[2], s[3], s[4]]);
        tch::no_grad(|| self.vgg.features(&flat, &self.taps))
    }

    /// [`Self::reconstruction`] with the target's VGG16 features already computed
    /// ([`Self::target_features`]), so that several reconstructions of one target share them,
    /// over the views `views` `[N, V]` marks (`None`: all): the mean over the marked (frame
    /// set, view) entries, times V, which is the sum over views of the batch means when all
    /// are marked.
    fn reconstruction_against(
        &self,
        reconstruction: &Tensor,
        target: &Tensor,
        target_features: &[Tensor],
        views: Option<&Tensor>,
    ) -> (Tensor, Tensor) {
        let s = reconstruction.size();
        let (n, v) = (s[0], s[1]);
        let flat = |x: &Tensor| x.reshape([n * v, s[2], s[3], s[4]]);
        let per_view_mse = |a: &Tensor, b: &Tensor| {
            let squared = (a - b).square().view([n, v, -1]);
            match views {
                None => squared
                    .mean_dim(&[0i64, 2][..], false, Kind::Float)
                    .sum(Kind::Float),
                Some(views) => {
                    (squared.mean_dim(-1, false, Kind::Float) * views).sum(Kind::Float) * (v as f64)
                        / views.sum(Kind::Float).clamp_min(1.0)
                }
            }
        };
        let scaled = |term: Tensor, weight: f64| {
            scaled_term(term, weight, v, self.config.perceptual_scaling)
        };
        let pixel = scaled(
            per_view_mse(reconstruction, target),
            self.config.pixel_weight,
        );
        let mut perceptual = Tensor::zeros([], (Kind::Float, reconstruction.device()));
        if self.taps.is_empty() {
            return (perceptual, pixel);
        }
        let features = self.vgg.features(&flat(reconstruction), &self.taps);
        for (layer, weight) in self
            .config
            .perceptual_layers
            .iter()
            .zip(&self.config.perceptual_weights)
        {
            let Some(i) = tap_index(layer).and_then(|t| self.taps.iter().position(|&x| x == t))
            else {
                continue;
            };
            perceptual += scaled(per_view_mse(&features[i], &target_features[i]), *weight);
        }
        (perceptual, pixel)
    }
}

/// `[N, V]` the views whose reconstruction terms count: those present at t and at t + k
/// (`None`: all).
fn reconstructed_views(out: &TrainOutput) -> Option<Tensor> {
    match (&out.t.present, &out.tk.present) {
        (None, None) => None,
        (Some(t), None) => Some(t.shallow_clone()),
        (None, Some(tk)) => Some(tk.shallow_clone()),
        (Some(t), Some(tk)) => Some(t * tk),
    }
}

/// A reconstruction term summed over `views` views, scaled by its `weight` as `scaling` says:
/// `term weight`, or the authors' `V m / (0.99 s + 0.01 m)` of the mean over views `m`, with
/// `s = 1 / weight` and `m` in the denominator's graph (0 for a weight of 0).
pub fn scaled_term(term: Tensor, weight: f64, views: i64, scaling: PerceptualScaling) -> Tensor {
    match scaling {
        PerceptualScaling::Fixed => term * weight,
        PerceptualScaling::Authors if weight == 0.0 => term * 0.0,
        PerceptualScaling::Authors => {
            let mean = &term / views as f64;
            &mean / (&mean * 0.01 + 0.99 / weight) * views as f64
        }
    }
}

/// Mean distance, over the keypoints that draw in a view, between each view's detection and
/// the reprojected keypoint of `keypoints` (normalized image units); 0 without detections.
pub fn reprojection_error(keypoints: &KeypointOutput) -> Tensor {
    let projected = &keypoints.keypoints_2d;
    let Some(detected) = &keypoints.detected else {
        return Tensor::zeros([], (Kind::Float, projected.device()));
    };
    let kind = projected.kind();
    let distances = ((projected - detected)
        .square()
        .sum_dim_intlist(-1, false, kind)
        + 1e-12)
        .sqrt();
    let mask = keypoints.drawn.to_kind(kind);
    (distances * &mask).sum(kind) / mask.sum(kind).clamp_min(1.0)
}

/// Mean over frames, views and keypoints of the squared distance between each view's 3D
/// keypoint and their weighted mean (cube-normalized units); 0 without per-view keypoints.
pub fn consistency_loss(keypoints: &KeypointOutput) -> Tensor {
    let Some(per_view) = &keypoints.per_view else {
        return Tensor::zeros([], (Kind::Float, keypoints.normalized.device()));
    };
    let kind = per_view.kind();
    let deviations = (per_view - keypoints.normalized.unsqueeze(1))
        .square()
        .sum_dim_intlist(-1, false, kind);
    match &keypoints.present {
        None => deviations.mean(kind),
        Some(present) => {
            let weights = present.unsqueeze(-1).expand_as(&deviations);
            (&deviations * &weights).sum(kind) / weights.sum(kind).clamp_min(1.0)
        }
    }
}

/// sum_{i != j} exp(-|u_i - u_j|^2 / (2 sigma^2)) for points `[M, J, 3]`, mean over M.
pub fn separation_loss(points: &Tensor, sigma: f64) -> Tensor {
    let j = points.size()[1];
    let diff = points.unsqueeze(2) - points.unsqueeze(1);
    let d2 = diff.square().sum_dim_intlist(-1, false, points.kind());
    let all =
        (d2 * (-0.5 / (sigma * sigma)))
            .exp()
            .sum_dim_intlist(&[1i64, 2][..], false, points.kind());
    (all - j as f64).mean(points.kind())
}

/// Length loss over active pairs of points `[M, J, 3]`: sum_p mean_M (l_p - avg_p)^2 (pairs
/// without an average yet contribute 0), and the batch mean length per pair (detached).
pub fn length_loss(
    points: &Tensor,
    pairs: &[(usize, usize)],
    active: &[bool],
    averages: &LengthAverages,
) -> (Tensor, Vec<f64>) {
    let device = points.device();
    let index = |pick: fn(&(usize, usize)) -> usize| {
        Tensor::from_slice(&pairs.iter().map(|p| pick(p) as i64).collect::<Vec<_>>())
            .to_device(device)
    };
    let a = points.index_select(1, &index(|p| p.0));
    let b = points.index_select(1, &index(|p| p.1));
    let lengths = ((a - b).square().sum_dim_intlist(-1, false, points.kind()) + 1e-12).sqrt();
    let batch_means =
        Vec::<f64>::try_from(lengths.detach().mean_dim(0, false, Kind::Double)).unwrap_or_default();
    let weights: Vec<f64> = (0..pairs.len())
        .map(|p| {
            if active[p] && averages.seen[p] {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mask = Tensor::from_slice(&weights)
        .to_kind(points.kind())
        .to_device(device);
    let target = Tensor::from_slice(&averages.values)
        .to_kind(points.kind())
        .to_device(device);
    let loss = ((lengths - target)
        .square()
        .mean_dim(0, false, points.kind())
        * mask)
        .sum(points.kind());
    (loss, batch_means)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_authors_scaling_is_the_fixed_one_near_the_scale_and_bounded_far_from_it() {
        let scaled = |m: f64, scaling| {
            let term = Tensor::from_slice(&[3.0 * m]).sum(Kind::Double);
            scaled_term(term, 0.5, 3, scaling).double_value(&[])
        };
        // The scale is 1 / 0.5 = 2: a mean of 2 per view costs 1 per view either way.
        assert!((scaled(2.0, PerceptualScaling::Authors) - 3.0).abs() < 1e-12);
        assert!((scaled(2.0, PerceptualScaling::Fixed) - 3.0).abs() < 1e-12);
        // 1000 times the scale: fixed 3000, the authors' 3 * 2000 / (1.98 + 20).
        assert!((scaled(2000.0, PerceptualScaling::Fixed) - 3000.0).abs() < 1e-9);
        let far = scaled(2000.0, PerceptualScaling::Authors);
        assert!(
            (far - 3.0 * 2000.0 / (0.99 * 2.0 + 20.0)).abs() < 1e-9,
            "{far}"
        );
        assert!(
            scaled(1e12, PerceptualScaling::Authors) < 300.0 + 1e-6,
            "bounded by 100 a view"
        );
        let zero = scaled_term(Tensor::from(5.0), 0.0, 1, PerceptualScaling::Authors);
        assert_eq!(zero.double_value(&[]), 0.0);
    }

    #[test]
    fn the_authors_scaling_keeps_the_term_in_its_denominator_graph() {
        // d/dm [V m / (0.99 s + 0.01 m)] = V 0.99 s / (0.99 s + 0.01 m)^2, and the mean m is
        // the term over V = 2 views, so d/dterm = 0.99 s / (0.99 s + 0.01 m)^2.
        let term = Tensor::from(30.0f64).set_requires_grad(true);
        let out = scaled_term(term.shallow_clone(), 0.1, 2, PerceptualScaling::Authors);
        out.backward();
        let (s, m): (f64, f64) = (10.0, 15.0);
        let expected = 0.99 * s / (0.99 * s + 0.01 * m).powi(2);
        let got = term.grad().double_value(&[]);
        assert!((got - expected).abs() < 1e-12, "{got} against {expected}");
    }
}
