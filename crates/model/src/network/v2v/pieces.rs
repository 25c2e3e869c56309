//! V2V's backward pass one piece at a time (`model.v2v.recompute`): the forward pass runs
//! without autograd and keeps only the tensors between pieces (the front layer, each front
//! residual block, the finest level's skip block, its path through the coarser levels, its
//! merge block, the back layers with the output convolution); the backward pass runs each
//! piece again with autograd, the last first, so that it holds one piece's activations at
//! once instead of the whole network's.

use super::V2v;
use tch::{Kind, Tensor};

/// The tensors between the pieces of a forward pass in train mode.
#[derive(Debug)]
pub(crate) struct Pieces {
    /// The front layer's output, then each front residual block's: the last is the finest
    /// level's input.
    front: Vec<Tensor>,
    /// The finest level's skip block output and its path through the coarser levels (absent
    /// with a single level, which is then one piece).
    finest: Option<(Tensor, Tensor)>,
    /// The finest level's output, which the back layers read.
    merged: Tensor,
}

impl V2v {
    /// `forward_t(volumes, true)` without autograd, and the tensors between its pieces.
    pub(crate) fn forward_in_pieces(&self, volumes: &Tensor) -> (Tensor, Pieces) {
        tch::no_grad(|| {
            let mut front = vec![self.front_layer(volumes, true)];
            for block in &self.front_res {
                let input = front.last().expect("the front layer's output is first");
                front.push(block.forward_t(input, true));
            }
            let x = front.last().expect("the front layer's output is first");
            let (finest, merged) = match self.levels.first() {
                None => (None, self.level(0, x, true)),
                Some(level) => {
                    let skip = level.skip.forward_t(x, true);
                    let coarser = self.descend(0, x, true);
                    let merged = level.merge.forward_t(&(&coarser + &skip), true);
                    (Some((skip, coarser)), merged)
                }
            };
            let output = self.back_and_out(&merged, true);
            (
                output,
                Pieces {
                    front,
                    finest,
                    merged,
                },
            )
        })
    }

    /// Back-propagates `grad`, the gradient of the output of [`V2v::forward_in_pieces`] on
    /// `volumes`, into V2V's weights one piece at a time; returns the gradient of `volumes`.
    /// Each piece's batch norms see the batch they saw in the forward pass, so they give the
    /// same gradients; their running statistics move again (restoring them is the caller's).
    pub(crate) fn backward_in_pieces(
        &self,
        volumes: &Tensor,
        pieces: &Pieces,
        grad: &Tensor,
    ) -> Tensor {
        let grad = through(&pieces.merged, grad, |x| self.back_and_out(x, true));
        let x = pieces
            .front
            .last()
            .expect("the front layer's output is first");
        let mut grad = match (self.levels.first(), &pieces.finest) {
            (Some(level), Some((skip, coarser))) => {
                let merge_grad = through(&(coarser + skip), &grad, |sum| {
                    level.merge.forward_t(sum, true)
                });
                through(x, &merge_grad, |x| level.skip.forward_t(x, true))
                    + through(x, &merge_grad, |x| self.descend(0, x, true))
            }
            _ => through(x, &grad, |x| self.level(0, x, true)),
        };
        for (block, input) in self.front_res.iter().zip(&pieces.front).rev() {
            grad = through(input, &grad, |x| block.forward_t(x, true));
        }
        through(volumes, &grad, |x| self.front_layer(x, true))
    }
}

/// Runs `piece` with autograd on a leaf holding `input`, back-propagates `grad` (the
/// gradient of the piece's output) into the piece's weights and returns the gradient of
/// `input`.
fn through(input: &Tensor, grad: &Tensor, piece: impl FnOnce(&Tensor) -> Tensor) -> Tensor {
    let leaf = input.detach().set_requires_grad(true);
    (piece(&leaf) * grad).sum(Kind::Float).backward();
    leaf.grad()
}

#[cfg(test)]
mod tests {
    use super::*;
    use preset::model::{ConvInit, V2vConfig};
    use tch::{nn, Device};

    /// Gradients of every trainable variable of `vs`, by name.
    fn gradients(vs: &nn::VarStore) -> Vec<(String, Tensor)> {
        let mut all: Vec<(String, Tensor)> = vs
            .variables()
            .into_iter()
            .filter(|(_, t)| t.requires_grad())
            .map(|(name, t)| (name, t.grad().copy()))
            .collect();
        all.sort_by(|a, b| a.0.cmp(&b.0));
        all
    }

    #[test]
    fn backward_in_pieces_gives_the_gradients_of_one_backward_pass() {
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let config = V2vConfig {
            front_kernel: 7,
            front_width: Some(2),
            front_blocks: 2,
            widths: vec![4, 8, 8],
            middle_blocks: 1,
            back_layers: 2,
            recompute: true,
        };
        let v2v = V2v::new(&vs.root(), &config, 3, 5, ConvInit::Kaiming);
        let volumes = Tensor::randn([4, 3, 8, 8, 8], (Kind::Float, Device::Cpu));
        let output_grad = Tensor::randn([4, 5, 8, 8, 8], (Kind::Float, Device::Cpu));

        let leaf = volumes.copy().set_requires_grad(true);
        let output = v2v.forward_t(&leaf, true);
        (&output * &output_grad).sum(Kind::Float).backward();
        let (expected_input, expected) = (leaf.grad().copy(), gradients(&vs));
        for (_, mut t) in vs.variables() {
            if t.requires_grad() {
                t.zero_grad();
            }
        }

        let (pieced_output, pieces) = v2v.forward_in_pieces(&volumes);
        let input_grad = v2v.backward_in_pieces(&volumes, &pieces, &output_grad);
        let close = |a: &Tensor, b: &Tensor| {
            let scale = a.abs().max().double_value(&[]);
            (a - b).abs().max().double_value(&[]) <= 1e-5 * scale
        };
        assert!(close(&output, &pieced_output));
        assert!(close(&expected_input, &input_grad));
        let pieced = gradients(&vs);
        assert_eq!(expected.len(), pieced.len());
        assert!(expected.len() > 40, "{} variables", expected.len());
        for ((name, a), (_, b)) in expected.iter().zip(&pieced) {
            assert!(
                a.abs().max().double_value(&[]) > 0.0,
                "{name} has no gradient"
            );
            assert!(close(a, b), "{name}");
        }
    }
}
