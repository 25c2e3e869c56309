//! Training without keeping some stages' activations (`model.v2v.recompute`,
//! `model.recompute_encoder`): those stages run without autograd in the forward pass, their
//! outputs become leaves that collect the later stages' gradients, and the backward pass runs
//! them again, one stage at a time, so that it holds one stage's activations at once.

use super::v2v::Pieces;
use super::Bkind3d;
use crate::volume::unproject::{aggregate_views, unproject, VoxelGrid};
use tch::{nn, Tensor};

/// What [`Bkind3d::backward`] needs to recompute the volumetric stages that training did
/// not keep (`v2v.recompute`). The graph is cut at the V2V output and at the decoder's
/// encoder features, so that backward runs as passes that each hold one stage's (or one V2V
/// piece's) activations: the loss down to the cuts; V2V again, piece by piece, down to its
/// input; the unprojection again, into the head and the encoder (which the cuts lead back to)
/// once.
#[derive(Debug)]
pub(super) struct Recompute {
    pub volumetric: VolumetricCut,
    /// The encoder's deepest features with their graph, and the leaf the decoder read.
    pub features: Tensor,
    pub features_leaf: Tensor,
}

/// The volumetric stages run without autograd.
#[derive(Debug)]
pub(super) struct VolumetricCut {
    /// Heatmaps `[M, V, C, h, w]` with their graph back to the encoder (or to the leaf of
    /// an [`EncoderCut`]), and the grid they were unprojected with.
    pub heatmaps: Tensor,
    pub grid: VoxelGrid,
    /// The views aggregated (`None`: all).
    pub present: Option<Tensor>,
    /// The aggregated volumes, V2V's input, and the tensors between V2V's pieces.
    pub volumes: Tensor,
    pub pieces: Pieces,
    /// The V2V output: a leaf that collects the loss gradient.
    pub keypoint_volumes: Tensor,
}

/// The encoder and the geometry head run without autograd (`recompute_encoder`): the images
/// they read, and the leaves their outputs became, which collect the gradients of every
/// later stage; the backward pass runs both again on the images, last.
#[derive(Debug)]
pub(super) struct EncoderCut {
    /// `[M V, 3, H, W]`.
    pub images: Tensor,
    /// `[M V, C, h, w]` heatmaps, a leaf.
    pub heatmaps: Tensor,
    /// `[M V, F, H/32, W/32]` deepest encoder features, a leaf.
    pub deepest: Tensor,
}

/// `(with_graph * gradient of leaf).sum()`: its backward pass sends the gradient that `leaf`
/// collected into `with_graph`'s graph (`with_graph` holds the leaf's value, recomputed with
/// autograd). `None` when no gradient reached the leaf.
fn pull(with_graph: &Tensor, leaf: &Tensor) -> Option<Tensor> {
    collected(leaf).map(|gradient| weighted_sum(with_graph, &gradient))
}

/// `(with_graph * gradient).sum()`: its backward pass sends `gradient` into `with_graph`'s
/// graph.
fn weighted_sum(with_graph: &Tensor, gradient: &Tensor) -> Tensor {
    (with_graph * gradient).sum(with_graph.kind())
}

/// The gradient that reached `leaf`, if any did.
fn collected(leaf: &Tensor) -> Option<Tensor> {
    let gradient = leaf.grad();
    gradient.defined().then_some(gradient)
}

/// Back-propagates the sum of the terms that are there.
fn backward_sum(terms: impl IntoIterator<Item = Option<Tensor>>) {
    if let Some(total) = terms.into_iter().flatten().reduce(|a, b| a + b) {
        total.backward();
    }
}

/// Runs `pass` (a recomputed forward pass and its backward pass) and puts the running
/// statistics of `norms` back as they were: the first, autograd-free pass moved them already.
fn keeping_statistics<T>(norms: &[&nn::BatchNorm], pass: impl FnOnce() -> T) -> T {
    let saved: Vec<(Tensor, Tensor)> = norms
        .iter()
        .map(|bn| (bn.running_mean.copy(), bn.running_var.copy()))
        .collect();
    let result = pass();
    tch::no_grad(|| {
        for (bn, (mean, var)) in norms.iter().zip(&saved) {
            bn.running_mean.shallow_clone().copy_(mean);
            bn.running_var.shallow_clone().copy_(var);
        }
    });
    result
}

impl Bkind3d {
    /// The V2V passes, then the unprojection pass of a [`Recompute`], after the loss's.
    pub(super) fn backward_volumetric(&self, cut: &Recompute) {
        let volumetric = &cut.volumetric;
        let v2v = (self.v2v.as_ref()).expect("only a network with a V2V makes a volumetric cut");
        let volumes_gradient = collected(&volumetric.keypoint_volumes).map(|gradient| {
            keeping_statistics(&v2v.batch_norms(), || {
                let pieces = &volumetric.pieces;
                v2v.backward_in_pieces(&volumetric.volumes, pieces, &gradient)
            })
        });
        let volumes = aggregate_views(
            &unproject(&volumetric.heatmaps, &volumetric.grid),
            volumetric.present.as_ref(),
        );
        backward_sum([
            volumes_gradient.map(|gradient| weighted_sum(&volumes, &gradient)),
            pull(&cut.features, &cut.features_leaf),
        ]);
    }

    /// The encoder and head pass of an [`EncoderCut`], after every other.
    pub(super) fn backward_encoder(&self, cut: &EncoderCut) {
        let mut norms = self.encoder.batch_norms();
        norms.extend(self.head.batch_norms());
        keeping_statistics(&norms, || {
            let (heatmaps, deepest) = self.encode_images(&cut.images, true);
            backward_sum([pull(&heatmaps, &cut.heatmaps), pull(&deepest, &cut.deepest)]);
        });
    }
}
