//! Regressors from flattened discovered keypoints (`[N, 3 J_pred]`) to flattened ground-truth
//! joints (`[N, 3 J_true]`), fitted on the train split only.

pub mod linear;
pub mod mlp;

pub use linear::{least_squares, ridge, LinearMap};
pub use mlp::{Mlp, MlpOptions};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Which regressor the protocol fits.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regressor {
    /// Least squares without a bias term (the paper's protocol; the default).
    #[default]
    Linear,
    /// Ridge with an intercept; the authors' Human3.6M script used `alpha = 1`.
    Ridge {
        /// L2 penalty on the weights.
        alpha: f64,
    },
    /// A 2-layer perceptron (the paper's supplementary regressor).
    Mlp(MlpOptions),
}

impl Regressor {
    /// A one-line description for reports, e.g. `ridge (alpha 1, with intercept)`.
    pub fn describe(&self) -> String {
        match self {
            Regressor::Linear => "linear (least squares, no bias)".to_string(),
            Regressor::Ridge { alpha } => format!("ridge (alpha {alpha}, with intercept)"),
            Regressor::Mlp(o) => format!(
                "mlp ({} hidden ReLU units, {} full-batch Adam steps, lr {}, weight decay {}, seed {})",
                o.hidden, o.steps, o.learning_rate, o.weight_decay, o.seed
            ),
        }
    }

    /// Fits `inputs` `[N, D]` -> `targets` `[N, K]`; N >= 1 rows of finite values.
    pub fn fit(&self, inputs: &DMatrix<f64>, targets: &DMatrix<f64>) -> Fitted {
        match self {
            Regressor::Linear => Fitted::Linear(least_squares(inputs, targets)),
            Regressor::Ridge { alpha } => Fitted::Linear(ridge(inputs, targets, *alpha)),
            Regressor::Mlp(options) => Fitted::Mlp(Mlp::fit(inputs, targets, options)),
        }
    }
}

/// A fitted regressor.
#[derive(Clone, Debug, PartialEq)]
pub enum Fitted {
    /// Least squares or ridge.
    Linear(LinearMap),
    /// The perceptron.
    Mlp(Mlp),
}

impl Fitted {
    /// Predicts `[N, K]` from `[N, D]`.
    pub fn predict(&self, inputs: &DMatrix<f64>) -> DMatrix<f64> {
        match self {
            Fitted::Linear(map) => map.predict(inputs),
            Fitted::Mlp(mlp) => mlp.predict(inputs),
        }
    }
}
