//! The paper's second regressor: a 2-layer perceptron (one hidden ReLU layer, 50 units),
//! trained full-batch with Adam on standardized inputs and outputs; deterministic per seed.

use super::linear::transpose_product;
use nalgebra::{DMatrix, RowDVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows per gradient work item; fixed so that training is reproducible bit for bit.
const CHUNK_ROWS: usize = 4096;
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const ADAM_EPSILON: f64 = 1e-8;

/// Training settings of the MLP regressor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpOptions {
    /// Hidden units (paper: 50).
    pub hidden: usize,
    /// Full-batch Adam steps.
    pub steps: usize,
    /// Initial Adam learning rate, decayed to 0 on a cosine over the steps.
    pub learning_rate: f64,
    /// L2 penalty on the weights (not the biases), as scikit-learn's `alpha`.
    pub weight_decay: f64,
    /// Seed of the weight initialization.
    pub seed: u64,
}

impl Default for MlpOptions {
    fn default() -> Self {
        MlpOptions {
            hidden: 50,
            steps: 1000,
            learning_rate: 1e-2,
            weight_decay: 1e-4,
            seed: 0,
        }
    }
}

/// Per-column affine standardization `(v - mean) / scale`.
#[derive(Clone, Debug, PartialEq)]
struct Standardizer {
    mean: RowDVector<f64>,
    scale: RowDVector<f64>,
}

impl Standardizer {
    fn fit(data: &DMatrix<f64>) -> Standardizer {
        let mean = data.row_mean();
        let variance = data.row_variance();
        let scale = variance.map(|v| if v > 0.0 { v.sqrt() } else { 1.0 });
        Standardizer { mean, scale }
    }

    fn forward(&self, data: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = data.clone();
        for (j, mut column) in out.column_iter_mut().enumerate() {
            let (m, s) = (self.mean[j], self.scale[j]);
            column.apply(|v| *v = (*v - m) / s);
        }
        out
    }

    fn inverse(&self, data: &mut DMatrix<f64>) {
        for (j, mut column) in data.column_iter_mut().enumerate() {
            let (m, s) = (self.mean[j], self.scale[j]);
            column.apply(|v| *v = *v * s + m);
        }
    }
}

/// The parameters: `w1` `[D, H]`, `b1` `[H]`, `w2` `[H, K]`, `b2` `[K]`.
#[derive(Clone, Debug, PartialEq)]
struct Layers {
    w1: DMatrix<f64>,
    b1: RowDVector<f64>,
    w2: DMatrix<f64>,
    b2: RowDVector<f64>,
}

impl Layers {
    fn zeros_like(&self) -> Layers {
        Layers {
            w1: DMatrix::zeros(self.w1.nrows(), self.w1.ncols()),
            b1: RowDVector::zeros(self.b1.len()),
            w2: DMatrix::zeros(self.w2.nrows(), self.w2.ncols()),
            b2: RowDVector::zeros(self.b2.len()),
        }
    }

    fn add_assign(&mut self, other: &Layers) {
        self.w1 += &other.w1;
        self.b1 += &other.b1;
        self.w2 += &other.w2;
        self.b2 += &other.b2;
    }

    /// Hidden pre-activations `[N, H]` and outputs `[N, K]` of standardized inputs `[N, D]`.
    fn forward(&self, x: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut z = x * &self.w1;
        add_to_rows(&mut z, &self.b1);
        let mut out = z.map(|v| v.max(0.0)) * &self.w2;
        add_to_rows(&mut out, &self.b2);
        (z, out)
    }

    /// Gradient of `sum |out - y|^2 / (2 * normalizer)` over one chunk of rows.
    fn chunk_gradient(&self, x: &DMatrix<f64>, y: &DMatrix<f64>, normalizer: f64) -> Layers {
        let (z, out) = self.forward(x);
        let d_out = (out - y) / normalizer;
        let hidden = z.map(|v| v.max(0.0));
        let mut d_z = &d_out * self.w2.transpose();
        d_z.zip_apply(&z, |d, z| {
            if z <= 0.0 {
                *d = 0.0
            }
        });
        Layers {
            w1: transpose_product(x, &d_z),
            b1: d_z.row_sum(),
            w2: transpose_product(&hidden, &d_out),
            b2: d_out.row_sum(),
        }
    }
}

/// Adds `bias` `[K]` to every row of `matrix` `[N, K]` (column by column: contiguous).
fn add_to_rows(matrix: &mut DMatrix<f64>, bias: &RowDVector<f64>) {
    for (mut column, &b) in matrix.column_iter_mut().zip(bias.iter()) {
        column.add_scalar_mut(b);
    }
}

/// A trained MLP regressor.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    inputs: Standardizer,
    outputs: Standardizer,
    layers: Layers,
}

impl Mlp {
    /// Trains on `x` `[N, D]` -> `y` `[N, K]` (N >= 1).
    pub fn fit(x: &DMatrix<f64>, y: &DMatrix<f64>, options: &MlpOptions) -> Mlp {
        let inputs = Standardizer::fit(x);
        let outputs = Standardizer::fit(y);
        let (xs, ys) = (inputs.forward(x), outputs.forward(y));
        let chunks: Vec<(DMatrix<f64>, DMatrix<f64>)> = (0..xs.nrows())
            .step_by(CHUNK_ROWS)
            .map(|start| {
                let rows = CHUNK_ROWS.min(xs.nrows() - start);
                (
                    xs.rows(start, rows).into_owned(),
                    ys.rows(start, rows).into_owned(),
                )
            })
            .collect();
        let normalizer = (xs.nrows() * ys.ncols()) as f64;
        let mut layers = initial_layers(x.ncols(), options.hidden.max(1), y.ncols(), options.seed);
        let mut first = layers.zeros_like();
        let mut second = layers.zeros_like();
        for step in 0..options.steps {
            let partial: Vec<Layers> = chunks
                .par_iter()
                .map(|(cx, cy)| layers.chunk_gradient(cx, cy, normalizer))
                .collect();
            let mut gradient = layers.zeros_like();
            for g in &partial {
                gradient.add_assign(g);
            }
            gradient.w1 += options.weight_decay * &layers.w1;
            gradient.w2 += options.weight_decay * &layers.w2;
            let progress = step as f64 / options.steps as f64;
            let rate =
                options.learning_rate * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos());
            let t = (step + 1) as i32;
            let (c1, c2) = (1.0 - BETA1.powi(t), 1.0 - BETA2.powi(t));
            let adam = |p: &mut [f64], g: &[f64], m: &mut [f64], v: &mut [f64]| {
                for i in 0..p.len() {
                    m[i] = BETA1 * m[i] + (1.0 - BETA1) * g[i];
                    v[i] = BETA2 * v[i] + (1.0 - BETA2) * g[i] * g[i];
                    p[i] -= rate * (m[i] / c1) / ((v[i] / c2).sqrt() + ADAM_EPSILON);
                }
            };
            adam(
                layers.w1.as_mut_slice(),
                gradient.w1.as_slice(),
                first.w1.as_mut_slice(),
                second.w1.as_mut_slice(),
            );
            adam(
                layers.b1.as_mut_slice(),
                gradient.b1.as_slice(),
                first.b1.as_mut_slice(),
                second.b1.as_mut_slice(),
            );
            adam(
                layers.w2.as_mut_slice(),
                gradient.w2.as_slice(),
                first.w2.as_mut_slice(),
                second.w2.as_mut_slice(),
            );
            adam(
                layers.b2.as_mut_slice(),
                gradient.b2.as_slice(),
                first.b2.as_mut_slice(),
                second.b2.as_mut_slice(),
            );
        }
        Mlp {
            inputs,
            outputs,
            layers,
        }
    }

    /// Predicts `[N, K]` from inputs `[N, D]`.
    pub fn predict(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let (_, mut out) = self.layers.forward(&self.inputs.forward(x));
        self.outputs.inverse(&mut out);
        out
    }
}

/// Glorot-uniform weights and biases (as scikit-learn's MLP), from a SplitMix64 stream.
fn initial_layers(inputs: usize, hidden: usize, outputs: usize, seed: u64) -> Layers {
    let mut state = seed;
    let mut uniform = move |bound: f64| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        let unit = (z >> 11) as f64 / (1u64 << 53) as f64;
        bound * (2.0 * unit - 1.0)
    };
    let bound1 = (6.0 / (inputs + hidden) as f64).sqrt();
    let bound2 = (6.0 / (hidden + outputs) as f64).sqrt();
    Layers {
        w1: DMatrix::from_fn(inputs, hidden, |_, _| uniform(bound1)),
        b1: RowDVector::from_fn(hidden, |_, _| uniform(bound1)),
        w2: DMatrix::from_fn(hidden, outputs, |_, _| uniform(bound2)),
        b2: RowDVector::from_fn(outputs, |_, _| uniform(bound2)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_differences() {
        let x = DMatrix::from_fn(7, 3, |i, j| ((i * 3 + j) as f64 * 0.37).sin());
        let y = DMatrix::from_fn(7, 2, |i, j| ((i + 5 * j) as f64 * 0.61).cos());
        let layers = initial_layers(3, 4, 2, 11);
        let loss = |l: &Layers| (l.forward(&x).1 - &y).norm_squared() / (2.0 * 14.0);
        let mut gradient = layers.chunk_gradient(&x, &y, 14.0);
        let parameters: [fn(&mut Layers) -> &mut [f64]; 4] = [
            |l| l.w1.as_mut_slice(),
            |l| l.b1.as_mut_slice(),
            |l| l.w2.as_mut_slice(),
            |l| l.b2.as_mut_slice(),
        ];
        let h = 1e-6;
        for (p, parameter) in parameters.iter().enumerate() {
            let analytic = parameter(&mut gradient).to_vec();
            for (i, a) in analytic.iter().enumerate() {
                let (mut plus, mut minus) = (layers.clone(), layers.clone());
                parameter(&mut plus)[i] += h;
                parameter(&mut minus)[i] -= h;
                let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
                assert!((numeric - a).abs() < 1e-7, "parameter {p} element {i}");
            }
        }
    }

    #[test]
    fn training_is_deterministic_per_seed() {
        let x = DMatrix::from_fn(50, 3, |i, j| ((i * 7 + j) as f64 * 0.13).sin());
        let y = DMatrix::from_fn(50, 2, |i, j| x[(i, j)] * 2.0 - x[(i, 2)]);
        let options = MlpOptions {
            steps: 20,
            ..MlpOptions::default()
        };
        let a = Mlp::fit(&x, &y, &options).predict(&x);
        let b = Mlp::fit(&x, &y, &options).predict(&x);
        assert_eq!(a, b);
        let other = Mlp::fit(&x, &y, &MlpOptions { seed: 1, ..options }).predict(&x);
        assert_ne!(a, other);
    }
}
