//! The whole BKinD-3D network: shared encoder and geometry head over views and times, the
//! volumetric bottleneck (unprojection, view aggregation, V2V, soft-argmax) or a baseline's
//! (per-view soft-argmax, then a DLT or depth maps), projection, keypoint drawings and the
//! reconstruction decoder.

pub mod decoder;
pub mod edge_floor;
pub mod encoder;
pub mod head;
pub mod memory;
mod recompute;
pub mod v2v;

use crate::network::decoder::Decoder;
use crate::network::edge_floor::raise_strongest_edges;
use crate::network::encoder::Encoder;
use crate::network::head::{GeometryHead, HeadOptions};
use crate::network::recompute::{EncoderCut, Recompute, VolumetricCut};
use crate::network::v2v::V2v;
use crate::volume::cameras::CameraTensors;
use crate::volume::depth::{depth_maps, unproject_points};
use crate::volume::edges::{edge_maps, keypoint_pairs, point_maps};
use crate::volume::presence::views_present;
use crate::volume::project::project_points;
use crate::volume::softargmax::soft_argmax;
use crate::volume::triangulate::{spatial_soft_argmax, triangulate};
use crate::volume::unproject::{aggregate_views, unproject, VoxelGrid};
use crate::ModelError;
use preset::model::{
    AbsentViews, BatchNormScale, Bottleneck, ConvInit, EdgeInit, Lifting, ModelConfig,
};
use tch::{nn, Tensor};

/// A training batch: frames at t and t+k, `[N, V, 3, H, W]` floats in [0, 1], and the
/// cameras that saw them (each S = 1 or S = N samples; the same object for both when the
/// cube does not move between the two frames).
#[derive(Clone, Copy)]
pub struct FramePair<'a> {
    /// Frames at t.
    pub t: &'a Tensor,
    /// Frames at t + k.
    pub tk: &'a Tensor,
    /// Cameras (and cubes) of the frames at t.
    pub cams_t: &'a CameraTensors,
    /// Cameras (and cubes) of the frames at t + k.
    pub cams_tk: &'a CameraTensors,
}

/// 3D keypoints of a batch and what they look like in each view.
#[derive(Debug)]
pub struct KeypointOutput {
    /// `[N, J, 3]` world units.
    pub keypoints: Tensor,
    /// `[N, J, 3]` cube-normalized units ([-1, 1] over the cube).
    pub normalized: Tensor,
    /// `[N, V, J, 2]` projections, normalized image coordinates.
    pub keypoints_2d: Tensor,
    /// `[N, V, J]` bool: the keypoint draws in the view (in front of the camera, inside the
    /// valid distortion radius, within `project::DRAW_EXTENT` of the image); the others draw
    /// no edge and get no gradient through that view.
    pub drawn: Tensor,
    /// `[N, J]` peak voxel probability of each keypoint's 3D heatmap (detached); with a
    /// baseline's lifting, the mean over views of each 2D heatmap's peak probability.
    pub confidence: Tensor,
    /// `[N, V, J, 2]` each view's own detections (normalized image coordinates), which the
    /// baselines lift; `None` for the volume.
    pub detected: Option<Tensor>,
    /// `[N, V, J, 3]` each view's own 3D keypoints (cube-normalized units), which the depth
    /// lifting averages; `None` for the others.
    pub per_view: Option<Tensor>,
    /// `[N, V]` 1.0 for the views that carry the subject, 0.0 for those left out of the
    /// frame set (blank, or seeing none of the cube: [`crate::volume::presence`]), whose
    /// keypoints are not `drawn` either; `None` when every view carries it.
    pub present: Option<Tensor>,
}

/// Everything the losses need from one training step.
#[derive(Debug)]
pub struct TrainOutput {
    /// `[N, V, 1, H, W]` predicted spatiotemporal difference S_hat, from the projected
    /// keypoints (with the depth lifting, from each view's detections).
    pub reconstruction: Tensor,
    /// `[N, V, 1, H, W]` the same from each view's detections, beside the one from the
    /// projected keypoints (triangulation lifting only).
    pub detected_reconstruction: Option<Tensor>,
    /// Keypoints at t.
    pub t: KeypointOutput,
    /// Keypoints at t + k.
    pub tk: KeypointOutput,
    /// `[P]` softplus'd edge weights (what the edge maps are drawn with).
    pub edge_weights: Tensor,
    /// `[P]` raw edge weights (a pair is active, in the skeleton, when > 0).
    pub raw_edge_weights: Tensor,
    /// The P keypoint pairs, in the order of the weights.
    pub pairs: Vec<(usize, usize)>,
    /// Set when the V2V activations were not kept (`v2v.recompute`).
    recompute: Option<Recompute>,
    /// Set when the encoder's and head's activations were not kept (`recompute_encoder`).
    encoder_cut: Option<EncoderCut>,
}

/// The encoder's deepest features and the keypoints of a batch of frame sets.
struct Encoded {
    features: Tensor,
    keypoints: KeypointOutput,
    /// Set when the volumetric stages ran without autograd.
    volumetric_cut: Option<VolumetricCut>,
    /// Set when the encoder and the head ran without autograd.
    encoder_cut: Option<EncoderCut>,
}

/// The BKinD-3D network. [`Bkind3d::keypoints`] maps N frame sets `[N, V, 3, H, W]` (floats
/// in [0, 1]) and their cameras to 3D keypoints: the [`Encoder`] and the [`GeometryHead`]
/// turn each of the N V images into C heatmaps `[N, V, C, h, w]` (h = H/4); these are
/// unprojected into the cube of B^3 voxels and softmax-aggregated over views
/// (`[N, C, B, B, B]`);
/// the [`V2v`] makes J keypoint volumes `[N, J, B, B, B]`, and a 3D soft-argmax their points
/// `[N, J, 3]` in world units, projected into every view (`[N, V, J, 2]`, see
/// [`KeypointOutput`]). Training ([`Bkind3d::forward_train`]) runs the frames at t and t + k
/// through that in one batch of M = 2 N frame sets, draws the projected keypoints of both
/// times as edge maps (or point blobs) at five scales, and the [`Decoder`] reconstructs from
/// them and the encoder's deepest features at t the spatiotemporal difference
/// `[N, V, 1, H, W]` (see [`TrainOutput`]). The P learned edge weights are variables under
/// `edges` (they have their own optimizer).
#[derive(Debug)]
pub struct Bkind3d {
    config: ModelConfig,
    encoder: Encoder,
    head: GeometryHead,
    /// Absent with a baseline's lifting.
    v2v: Option<V2v>,
    decoder: Decoder,
    raw_edges: Tensor,
    pairs: Vec<(usize, usize)>,
}

impl Bkind3d {
    /// Builds the network under `vs`; the edge weights live under `vs / "edges"` (their
    /// own optimizer). The configuration must have passed `ModelConfig::validate`.
    ///
    /// # Panics
    ///
    /// When the embedded VGG16 weights of a `vgg16` encoder fail their SHA-256 check (a
    /// corrupt build; [`Bkind3d::try_new`] returns that as an error).
    pub fn new(vs: &nn::Path, config: &ModelConfig) -> Self {
        Self::try_new(vs, config).expect("the embedded VGG16 weights are intact")
    }

    /// [`Bkind3d::new`], with the embedded weights' check as an error.
    pub fn try_new(vs: &nn::Path, config: &ModelConfig) -> Result<Self, ModelError> {
        let encoder = Encoder::new(&(vs / "encoder"), &config.encoder)?;
        let widths = encoder.widths();
        let init_2d = match config.conv_init {
            ConvInit::Kaiming => nn::init::DEFAULT_KAIMING_UNIFORM,
            ConvInit::Authors => nn::Init::Randn {
                mean: 0.0,
                stdev: 0.01,
            },
        };
        let edge_init = match config.edge_init {
            EdgeInit::Constant(value) => nn::Init::Const(value),
            EdgeInit::Normal => nn::Init::Randn {
                mean: 0.0,
                stdev: 1.0,
            },
        };
        let drawing = match config.bottleneck {
            Bottleneck::Edge => 2,
            Bottleneck::Point => 2 * config.keypoints,
        };
        let pairs = match config.bottleneck {
            Bottleneck::Edge => keypoint_pairs(config.keypoints),
            Bottleneck::Point => Vec::new(),
        };
        let net = Bkind3d {
            head: GeometryHead::new(
                &(vs / "head"),
                widths,
                config.head_width,
                config.heatmap_channels,
                HeadOptions {
                    kind: config.head,
                    init: init_2d,
                    stride4_centre: encoder.stride4_centre(),
                },
            ),
            v2v: (config.lifting == Lifting::Volume).then(|| {
                V2v::new(
                    &(vs / "v2v"),
                    &config.v2v,
                    config.heatmap_channels,
                    config.keypoints,
                    config.conv_init,
                )
            }),
            decoder: Decoder::new(
                &(vs / "decoder"),
                widths[3],
                drawing,
                &config.decoder_widths,
                &config.decoder,
                init_2d,
            ),
            raw_edges: (vs / "edges").var("raw", &[pairs.len() as i64], edge_init),
            pairs,
            encoder,
            config: config.clone(),
        };
        if config.batch_norm_scale == BatchNormScale::Uniform {
            tch::no_grad(|| {
                for norm in net.batch_norms() {
                    if let Some(scale) = &norm.ws {
                        let _ = scale.shallow_clone().uniform_(0.0, 1.0);
                    }
                }
            });
        }
        Ok(net)
    }

    /// Every batch norm of the network.
    fn batch_norms(&self) -> Vec<&nn::BatchNorm> {
        let mut norms = self.encoder.batch_norms();
        norms.extend(self.head.batch_norms());
        if let Some(v2v) = &self.v2v {
            norms.extend(v2v.batch_norms());
        }
        norms.extend(self.decoder.batch_norms());
        norms
    }

    /// The configuration the network was built from.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// `[P]` softplus of the raw edge weights.
    pub fn edge_weights(&self) -> Tensor {
        self.raw_edges.softplus()
    }

    /// `[P]` raw edge weights; a pair is active (in the skeleton) when its raw weight is > 0.
    pub fn raw_edge_weights(&self) -> Tensor {
        self.raw_edges.shallow_clone()
    }

    /// The keypoint pairs (m, n), m < n, in weight order.
    pub fn edge_pairs(&self) -> Vec<(usize, usize)> {
        self.pairs.clone()
    }

    /// Raises the strongest edge of every keypoint whose edges all have raw weights below
    /// `floor` to `floor` (outside autograd); returns how many keypoints it raised.
    pub fn keep_every_keypoint_drawn(&self, floor: f64) -> usize {
        raise_strongest_edges(&self.raw_edges, &self.pairs, self.config.keypoints, floor)
    }

    /// Checks `frames` is `[N, V, 3, H, W]` with V = the cameras' views, H = W = input_size,
    /// that the cameras hold 1 or N samples, and that the triangulation lifting has two views.
    pub fn check_frames(&self, frames: &Tensor, cams: &CameraTensors) -> Result<(), ModelError> {
        if self.config.lifting == Lifting::Triangulation && cams.views() < 2 {
            return Err(ModelError::TooFewViews {
                views: cams.views(),
            });
        }
        let s = self.config.input_size as i64;
        let expected = [cams.views() as i64, 3, s, s];
        let size = frames.size();
        if size.len() != 5 || size[1..] != expected {
            return Err(ModelError::FrameShape {
                shape: size,
                views: cams.views(),
                size: s,
            });
        }
        let samples = cams.sample_count() as i64;
        if samples != 1 && samples != size[0] {
            return Err(ModelError::CameraSamples {
                samples: samples as usize,
                batch: size[0] as usize,
            });
        }
        Ok(())
    }

    /// 3D keypoints of frames `[N, V, 3, H, W]` (float in [0, 1]); see [`KeypointOutput`].
    pub fn keypoints(&self, frames: &Tensor, cams: &CameraTensors, train: bool) -> KeypointOutput {
        self.encode(frames, cams, train, false).keypoints
    }

    /// One training forward pass: the frames at t and t+k of `pair` go through the encoder
    /// in one batch of 2 N V images.
    pub fn forward_train(&self, pair: &FramePair) -> Result<TrainOutput, ModelError> {
        let size = pair.t.size();
        let (n, v) = (size[0], size[1]);
        let both_cams;
        let cams = if std::ptr::eq(pair.cams_t, pair.cams_tk) && pair.cams_t.sample_count() == 1 {
            pair.cams_t
        } else {
            let count = n as usize;
            both_cams = CameraTensors::cat(&[
                &pair.cams_t.expand_to(count)?,
                &pair.cams_tk.expand_to(count)?,
            ])?;
            &both_cams
        };
        let encoded = self.encode(&Tensor::cat(&[pair.t, pair.tk], 0), cams, true, true);
        let both = encoded.keypoints;
        let features_t = encoded.features.narrow(0, 0, n * v);
        let (features_t, recompute) = match encoded.volumetric_cut {
            None => (features_t, None),
            Some(volumetric) => {
                let features_leaf = features_t.detach().set_requires_grad(true);
                let cut = Recompute {
                    volumetric,
                    features: features_t,
                    features_leaf: features_leaf.shallow_clone(),
                };
                (features_leaf, Some(cut))
            }
        };
        let (h, w) = (size[3], size[4]);
        let weights = self.edge_weights();
        let projected = || self.drawings(&both.keypoints_2d, &both.drawn, &weights, (h, w));
        // The detections lie in their image: each draws in its view.
        let own = |detected| self.drawings(detected, &both.drawn.ones_like(), &weights, (h, w));
        let (reconstruction, detected_reconstruction) = match (&both.detected, self.config.lifting)
        {
            (Some(detected), Lifting::Depth) => (
                self.decoder.forward_t(&features_t, &own(detected), true),
                None,
            ),
            (Some(detected), Lifting::Triangulation) => {
                let drawings: Vec<Tensor> = projected()
                    .iter()
                    .zip(&own(detected))
                    .map(|(a, b)| Tensor::cat(&[a, b], 0))
                    .collect();
                let features = Tensor::cat(&[&features_t, &features_t], 0);
                let both_ways = self.decoder.forward_t(&features, &drawings, true);
                let halves = both_ways.split(n * v, 0);
                let own = halves[1].view([n, v, 1, h, w]);
                (halves[0].shallow_clone(), Some(own))
            }
            _ => (
                self.decoder.forward_t(&features_t, &projected(), true),
                None,
            ),
        };
        let reconstruction = reconstruction.view([n, v, 1, h, w]);
        let split = |t: &Tensor| {
            let parts = t.split(n, 0);
            (parts[0].shallow_clone(), parts[1].shallow_clone())
        };
        let (k_t, k_tk) = split(&both.keypoints);
        let (u_t, u_tk) = split(&both.normalized);
        let (p_t, p_tk) = split(&both.keypoints_2d);
        let (s_t, s_tk) = split(&both.drawn);
        let (c_t, c_tk) = split(&both.confidence);
        let split_some = |t: &Option<Tensor>| match t {
            Some(t) => {
                let (a, b) = split(t);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        let (d_t, d_tk) = split_some(&both.detected);
        let (w_t, w_tk) = split_some(&both.per_view);
        let (v_t, v_tk) = split_some(&both.present);
        Ok(TrainOutput {
            reconstruction,
            detected_reconstruction,
            t: KeypointOutput {
                keypoints: k_t,
                normalized: u_t,
                keypoints_2d: p_t,
                drawn: s_t,
                confidence: c_t,
                detected: d_t,
                per_view: w_t,
                present: v_t,
            },
            tk: KeypointOutput {
                keypoints: k_tk,
                normalized: u_tk,
                keypoints_2d: p_tk,
                drawn: s_tk,
                confidence: c_tk,
                detected: d_tk,
                per_view: w_tk,
                present: v_tk,
            },
            raw_edge_weights: self.raw_edge_weights(),
            edge_weights: weights,
            pairs: self.pairs.clone(),
            recompute,
            encoder_cut: encoded.encoder_cut,
        })
    }

    /// The decoder's inputs at its five scales for the 2 N frame sets of a pair (t first) of
    /// an `image` (h, w) input: `points` `[2N, V, J, 2]` where `drawn` `[2N, V, J]`, as edge
    /// maps with `weights` or as blobs, each `[N V, 2 E, h_i, w_i]` with t and t + k side by
    /// side per view.
    fn drawings(
        &self,
        points: &Tensor,
        drawn: &Tensor,
        weights: &Tensor,
        image: (i64, i64),
    ) -> Vec<Tensor> {
        let size = points.size();
        let (n, v) = (size[0] / 2, size[1]);
        self.config
            .edge_variances
            .iter()
            .enumerate()
            .map(|(i, &variance)| {
                let scale = 32 >> i;
                let grid = (image.0 / scale, image.1 / scale);
                let maps = match self.config.bottleneck {
                    Bottleneck::Edge => {
                        edge_maps(points, drawn, &self.pairs, weights, grid, variance)
                    }
                    Bottleneck::Point => point_maps(points, drawn, grid, variance),
                };
                let e = maps.size()[2];
                let halves = maps.view([2, n * v, e, grid.0, grid.1]);
                Tensor::cat(&[halves.get(0), halves.get(1)], 1)
            })
            .collect()
    }

    /// Back-propagates `loss`, a function of `out`, into every parameter (recomputing the
    /// stages whose activations were not kept on the way, see `recompute`).
    pub fn backward(&self, out: &TrainOutput, loss: &Tensor) {
        loss.backward();
        if let Some(cut) = &out.recompute {
            self.backward_volumetric(cut);
        }
        if let Some(cut) = &out.encoder_cut {
            self.backward_encoder(cut);
        }
    }

    /// Images `[M V, 3, H, W]` -> heatmaps `[M V, C, h, w]` and the encoder's deepest
    /// features `[M V, F, H/32, W/32]`.
    fn encode_images(&self, images: &Tensor, train: bool) -> (Tensor, Tensor) {
        let mut pyramid = self.encoder.forward_t(images, train);
        let heatmaps = self.head.forward_t(&pyramid, train);
        let deepest = pyramid.pop().expect("the encoder returns four levels");
        (heatmaps, deepest)
    }

    /// Frames `[M, V, 3, H, W]` -> deepest encoder features `[M V, F, H/32, W/32]` and
    /// keypoints of the M samples. With `recompute` (a training pass that
    /// [`Bkind3d::backward`] completes), the stages the configuration says to recompute run
    /// without autograd.
    fn encode(
        &self,
        frames: &Tensor,
        cams: &CameraTensors,
        train: bool,
        recompute: bool,
    ) -> Encoded {
        let size = frames.size();
        let (m, v) = (size[0], size[1]);
        let present = match self.config.absent_views {
            AbsentViews::LeaveOut => views_present(frames, cams),
            AbsentViews::Keep => None,
        };
        let images = frames.reshape([m * v, size[2], size[3], size[4]]);
        let (heatmaps, deepest, encoder_cut) = if recompute && self.config.recompute_encoder {
            let (heatmaps, deepest) = tch::no_grad(|| self.encode_images(&images, train));
            let cut = EncoderCut {
                images,
                heatmaps: heatmaps.set_requires_grad(true),
                deepest: deepest.set_requires_grad(true),
            };
            (
                cut.heatmaps.shallow_clone(),
                cut.deepest.shallow_clone(),
                Some(cut),
            )
        } else {
            let (heatmaps, deepest) = self.encode_images(&images, train);
            (heatmaps, deepest, None)
        };
        let hs = heatmaps.size();
        let heatmaps = heatmaps.view([m, v, hs[1], hs[2], hs[3]]);
        let present = present.as_ref();
        let (mut keypoints, volumetric_cut) = match (&self.v2v, self.config.lifting) {
            (Some(v2v), _) => self.volumetric(v2v, heatmaps, cams, present, train, recompute),
            (None, Lifting::Depth) => (depth_lifted(&heatmaps, cams, present), None),
            (None, _) => (triangulated(&heatmaps, cams, present), None),
        };
        if let Some(present) = present {
            keypoints.drawn = keypoints.drawn.logical_and(&present.gt(0.5).unsqueeze(-1));
            keypoints.present = Some(present.shallow_clone());
        }
        Encoded {
            features: deepest,
            keypoints,
            volumetric_cut,
            encoder_cut,
        }
    }

    /// Heatmaps `[M, V, C, h, w]` -> keypoints through the volume: unprojection, aggregation
    /// over the `present` views, `v2v`, the 3D soft-argmax; with `recompute` as in
    /// [`Bkind3d::encode`].
    fn volumetric(
        &self,
        v2v: &V2v,
        heatmaps: Tensor,
        cams: &CameraTensors,
        present: Option<&Tensor>,
        train: bool,
        recompute: bool,
    ) -> (KeypointOutput, Option<VolumetricCut>) {
        let grid = VoxelGrid::new(cams, self.config.volume_side);
        let cut = recompute && train && self.config.v2v.recompute && heatmaps.requires_grad();
        let (keypoint_volumes, volumetric_cut) = if cut {
            let volumes = tch::no_grad(|| aggregate_views(&unproject(&heatmaps, &grid), present));
            let (output, pieces) = v2v.forward_in_pieces(&volumes);
            let output = output.set_requires_grad(true);
            let cut = VolumetricCut {
                heatmaps,
                grid,
                present: present.map(Tensor::shallow_clone),
                volumes,
                pieces,
                keypoint_volumes: output.shallow_clone(),
            };
            (output, Some(cut))
        } else {
            let volumes = aggregate_views(&unproject(&heatmaps, &grid), present);
            (v2v.forward_t(&volumes, train), None)
        };
        let centres = cams.voxel_centres(self.config.volume_side);
        let located = soft_argmax(
            &keypoint_volumes,
            &centres,
            self.config.softargmax_multiplier,
        );
        let projection = project_points(&located.points, cams);
        let output = KeypointOutput {
            normalized: cams.to_cube_units(&located.points),
            keypoints: located.points,
            keypoints_2d: projection.normalized,
            drawn: projection.drawn,
            confidence: located.peak,
            detected: None,
            per_view: None,
            present: None,
        };
        (output, volumetric_cut)
    }
}

/// Heatmaps `[M, V, J, h, w]` -> keypoints by the triangulation baseline: each view's
/// spatial soft-argmax, a DLT of the detections with every `present` view weighted alike,
/// and the projection of the result into every view.
fn triangulated(
    heatmaps: &Tensor,
    cams: &CameraTensors,
    present: Option<&Tensor>,
) -> KeypointOutput {
    let detections = spatial_soft_argmax(heatmaps);
    let weights = match present {
        None => detections.peak.ones_like(),
        Some(present) => present.unsqueeze(-1).expand_as(&detections.peak),
    };
    let points = triangulate(&detections.points, &weights, cams);
    let projection = project_points(&points, cams);
    KeypointOutput {
        normalized: cams.to_cube_units(&points),
        keypoints: points,
        keypoints_2d: projection.normalized,
        drawn: projection.drawn,
        confidence: detections.peak.mean_dim(1, false, heatmaps.kind()),
        detected: Some(detections.points),
        per_view: None,
        present: None,
    }
}

/// Heatmaps `[M, V, J + 1, h, w]` (J keypoint maps, then a depth map) -> keypoints by the
/// depth-map baseline: each view's spatial soft-argmax and expected depth under each
/// keypoint's heatmap, unprojected per view, then averaged over the `present` views weighted
/// by each heatmap's peak probability; and the projection of the average into every view.
fn depth_lifted(
    heatmaps: &Tensor,
    cams: &CameraTensors,
    present: Option<&Tensor>,
) -> KeypointOutput {
    let kind = heatmaps.kind();
    let j = heatmaps.size()[2] - 1;
    let detections = spatial_soft_argmax(&heatmaps.narrow(2, 0, j));
    let depths = (&detections.probabilities * depth_maps(&heatmaps.narrow(2, j, 1), cams))
        .sum_dim_intlist(&[3i64, 4][..], false, kind);
    let per_view = unproject_points(&detections.points, &depths, cams);
    let peaks = match present {
        None => detections.peak.shallow_clone(),
        Some(present) => &detections.peak * present.unsqueeze(-1),
    };
    let weights = &peaks / peaks.sum_dim_intlist(1, true, kind);
    let points = (&per_view * weights.unsqueeze(-1)).sum_dim_intlist(1, false, kind);
    let projection = project_points(&points, cams);
    let size = per_view.size();
    let per_view = cams
        .to_cube_units(&per_view.view([size[0], -1, 3]))
        .view(size.as_slice());
    KeypointOutput {
        normalized: cams.to_cube_units(&points),
        keypoints: points,
        keypoints_2d: projection.normalized,
        drawn: projection.drawn,
        confidence: detections.peak.mean_dim(1, false, kind),
        detected: Some(detections.points),
        per_view: Some(per_view),
        present: None,
    }
}
