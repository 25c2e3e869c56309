//! SGD-with-momentum and Adam written over the var-store's trainable tensors with no-grad
//! tensor ops (PyTorch's update rules), so that every buffer is ours to checkpoint, plus the
//! global gradient-norm clip.

use preset::train::{OptimizerConfig, OptimizerKind};
use tch::Tensor;

/// One optimizer over a named group of trainable tensors.
pub struct Optimizer {
    config: OptimizerConfig,
    params: Vec<(String, Tensor)>,
    /// Per parameter: SGD `[momentum]`, Adam `[exp_avg, exp_avg_sq]` (same shapes).
    buffers: Vec<Vec<Tensor>>,
    /// Updates applied so far (Adam's bias correction uses it).
    steps: u64,
}

impl Optimizer {
    /// An optimizer over `params` (name, tensor) with zero-initialized state.
    pub fn new(config: OptimizerConfig, params: Vec<(String, Tensor)>) -> Optimizer {
        let count = match config.kind {
            OptimizerKind::Sgd => 1,
            OptimizerKind::Adam => 2,
        };
        let buffers = params
            .iter()
            .map(|(_, p)| (0..count).map(|_| p.zeros_like().detach()).collect())
            .collect();
        Optimizer {
            config,
            params,
            buffers,
            steps: 0,
        }
    }

    /// The tensors this optimizer updates.
    pub fn params(&self) -> impl Iterator<Item = &Tensor> {
        self.params.iter().map(|(_, p)| p)
    }

    /// Updates applied so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Sets the learning rate (for schedules).
    pub fn set_lr(&mut self, lr: f64) {
        self.config.lr = lr;
    }

    /// Clears the accumulated gradients.
    pub fn zero_grad(&mut self) {
        for (_, p) in &mut self.params {
            p.zero_grad();
        }
    }

    /// Applies one update from the current gradients (parameters without a gradient are
    /// left alone, as PyTorch does).
    pub fn step(&mut self) {
        self.steps += 1;
        let c = self.config.clone();
        let step = self.steps as i32;
        tch::no_grad(|| {
            for ((_, p), buffers) in self.params.iter_mut().zip(&mut self.buffers) {
                let grad = p.grad();
                if !grad.defined() {
                    continue;
                }
                let mut g = grad.detach();
                if c.weight_decay != 0.0 {
                    g += &*p * c.weight_decay;
                }
                match c.kind {
                    OptimizerKind::Sgd => {
                        let momentum = &mut buffers[0];
                        let _ = momentum.g_mul_scalar_(c.momentum).g_add_(&g);
                        let _ = p.g_sub_(&(&*momentum * c.lr));
                    }
                    OptimizerKind::Adam => {
                        let [b1, b2] = c.betas;
                        let _ = buffers[0].g_mul_scalar_(b1).g_add_(&(&g * (1.0 - b1)));
                        let _ = buffers[1].g_mul_scalar_(b2).g_add_(&(&g * &g * (1.0 - b2)));
                        let correction1 = 1.0 - b1.powi(step);
                        let correction2 = 1.0 - b2.powi(step);
                        let denom = buffers[1].sqrt() / correction2.sqrt() + c.eps;
                        let _ = p.g_sub_(&(&buffers[0] / denom * (c.lr / correction1)));
                    }
                }
            }
        });
    }

    /// The state tensors, named `<prefix><buffer>/<param name>`.
    pub fn state_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let names = self.buffer_names();
        self.params
            .iter()
            .zip(&self.buffers)
            .flat_map(|((name, _), buffers)| {
                buffers
                    .iter()
                    .zip(names)
                    .map(move |(b, kind)| (format!("{prefix}{kind}/{name}"), b.shallow_clone()))
            })
            .collect()
    }

    /// Restores the state saved by [`Optimizer::state_tensors`]; `lookup` finds a tensor
    /// by its name. Returns the first missing or mis-shaped name as the error.
    pub fn load_state(
        &mut self,
        prefix: &str,
        steps: u64,
        lookup: &dyn Fn(&str) -> Option<Tensor>,
    ) -> Result<(), String> {
        let names = self.buffer_names();
        for ((name, _), buffers) in self.params.iter().zip(&mut self.buffers) {
            for (buffer, kind) in buffers.iter_mut().zip(names) {
                let key = format!("{prefix}{kind}/{name}");
                let saved = lookup(&key).ok_or_else(|| format!("missing tensor '{key}'"))?;
                if saved.size() != buffer.size() {
                    return Err(format!(
                        "tensor '{key}' has shape {:?}, expected {:?}",
                        saved.size(),
                        buffer.size()
                    ));
                }
                tch::no_grad(|| buffer.copy_(&saved));
            }
        }
        self.steps = steps;
        Ok(())
    }

    fn buffer_names(&self) -> &'static [&'static str] {
        match self.config.kind {
            OptimizerKind::Sgd => &["momentum"],
            OptimizerKind::Adam => &["exp_avg", "exp_avg_sq"],
        }
    }
}

/// Scales all gradients of `params` down so that their joint L2 norm is at most `max_norm`
/// (PyTorch's `clip_grad_norm_`); returns the norm before clipping.
pub fn clip_grad_norm<'a>(params: impl Iterator<Item = &'a Tensor>, max_norm: f64) -> f64 {
    let grads: Vec<Tensor> = params.map(Tensor::grad).filter(Tensor::defined).collect();
    if grads.is_empty() {
        return 0.0;
    }
    tch::no_grad(|| {
        let squares: Vec<Tensor> = grads
            .iter()
            .map(|g| g.square().sum(tch::Kind::Float))
            .collect();
        let norm = Tensor::stack(&squares, 0).sum(tch::Kind::Float).sqrt();
        let total = norm.double_value(&[]);
        let scale = max_norm / (total + 1e-6);
        if scale < 1.0 {
            for mut g in grads {
                let _ = g.g_mul_scalar_(scale);
            }
        }
        total
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Kind;

    fn config(kind: OptimizerKind, weight_decay: f64) -> OptimizerConfig {
        OptimizerConfig {
            kind,
            lr: 0.1,
            momentum: 0.9,
            weight_decay,
            betas: [0.9, 0.999],
            eps: 1e-8,
        }
    }

    /// Two steps on loss 0.5 |p|^2 (gradient p) from p = [1, -2].
    fn two_steps(config: OptimizerConfig) -> Vec<f64> {
        let p = Tensor::from_slice(&[1.0f64, -2.0]).set_requires_grad(true);
        let mut optimizer = Optimizer::new(config, vec![("p".into(), p.shallow_clone())]);
        for _ in 0..2 {
            optimizer.zero_grad();
            (p.square().sum(Kind::Double) * 0.5).backward();
            optimizer.step();
        }
        Vec::try_from(p.detach()).unwrap()
    }

    #[test]
    fn sgd_matches_pytorch_rule() {
        // g1 = 1.1 p, buf = 1.1 p, p1 = 0.89 p; g2 = 0.979 p, buf = 1.969 p, p2 = 0.6931 p.
        let got = two_steps(config(OptimizerKind::Sgd, 0.1));
        let p2 = 0.89 - 0.1 * 1.969;
        assert!(
            (got[0] - p2).abs() < 1e-12 && (got[1] + 2.0 * p2).abs() < 1e-12,
            "{got:?}"
        );
    }

    #[test]
    fn adam_matches_pytorch_rule() {
        // Reference from PyTorch's Adam formula evaluated in f64.
        let got = two_steps(config(OptimizerKind::Adam, 0.0));
        assert!((got[0] - 0.800_412_229_712_337_9).abs() < 1e-12, "{got:?}");
        assert!((got[1] + 1.800_166_486_621_092_7).abs() < 1e-12, "{got:?}");
    }

    #[test]
    fn state_round_trips_by_name() {
        let p = Tensor::from_slice(&[3.0f64]).set_requires_grad(true);
        let mut a = Optimizer::new(
            config(OptimizerKind::Adam, 0.0),
            vec![("w".into(), p.shallow_clone())],
        );
        (p.square().sum(Kind::Double)).backward();
        a.step();
        let saved: std::collections::HashMap<String, Tensor> =
            a.state_tensors("opt/").into_iter().collect();
        assert!(saved.contains_key("opt/exp_avg/w") && saved.contains_key("opt/exp_avg_sq/w"));
        let mut b = Optimizer::new(
            config(OptimizerKind::Adam, 0.0),
            vec![("w".into(), p.shallow_clone())],
        );
        b.load_state("opt/", a.steps(), &|n| {
            saved.get(n).map(Tensor::shallow_clone)
        })
        .unwrap();
        assert!(b
            .state_tensors("opt/")
            .iter()
            .zip(a.state_tensors("opt/"))
            .all(|(x, y)| x.1.equal(&y.1)));
        let missing = b.load_state("other/", 1, &|n| saved.get(n).map(Tensor::shallow_clone));
        assert!(missing.unwrap_err().contains("other/exp_avg/w"));
    }

    #[test]
    fn clipping_scales_to_the_limit() {
        let p = Tensor::from_slice(&[3.0f64, 4.0]).set_requires_grad(true);
        (p.square().sum(Kind::Double) * 0.5).backward();
        let norm = clip_grad_norm([&p].into_iter(), 1.0);
        assert!((norm - 5.0).abs() < 1e-9);
        let clipped: Vec<f64> = Vec::try_from(p.grad()).unwrap();
        assert!((clipped[0] - 0.6).abs() < 1e-6 && (clipped[1] - 0.8).abs() < 1e-6);
    }
}
