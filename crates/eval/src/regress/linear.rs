//! Closed-form linear regressors: least squares without a bias (the paper's protocol) and
//! ridge with an intercept (the authors' Human3.6M script, scikit-learn's `Ridge`).

use nalgebra::{DMatrix, RowDVector, SymmetricEigen};

/// Eigenvalues of a Gram matrix below this fraction of the largest are treated as zero
/// (singular values below 1e-6 of the largest, after column equilibration).
const RELATIVE_EIGEN_CUTOFF: f64 = 1e-12;

/// The affine map `x -> x W + b` on row vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearMap {
    /// `W`, `[inputs, outputs]`.
    pub weights: DMatrix<f64>,
    /// `b`, `[outputs]` (zero for the bias-free fit).
    pub intercept: RowDVector<f64>,
}

impl LinearMap {
    /// Applies the map to every row: `inputs` `[N, inputs]` -> `[N, outputs]`.
    pub fn predict(&self, inputs: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = inputs * &self.weights;
        for (mut column, &b) in out.column_iter_mut().zip(self.intercept.iter()) {
            if b != 0.0 {
                column.add_scalar_mut(b);
            }
        }
        out
    }
}

/// Minimum-norm least squares `argmin_W |X W - Y|` without a bias, `x` `[N, D]`, `y` `[N, K]`
/// (as `numpy.linalg.lstsq` for a well-conditioned `X`).
///
/// Columns are equilibrated to unit RMS, then the normal equations are solved through a
/// symmetric eigendecomposition with a pseudo-inverse (rank-deficient inputs are fine).
pub fn least_squares(x: &DMatrix<f64>, y: &DMatrix<f64>) -> LinearMap {
    let n = x.nrows().max(1) as f64;
    let mut gram = transpose_product(x, x);
    // Regressing a matrix on itself (the truth -> truth sanity row): X^T Y is the Gram matrix.
    let mut rhs = if std::ptr::eq(x, y) {
        gram.clone()
    } else {
        transpose_product(x, y)
    };
    // Equilibrate: columns of X scaled to unit RMS, i.e. G -> S G S, X^T Y -> S X^T Y.
    let scale: Vec<f64> = (0..gram.nrows())
        .map(|i| {
            let rms = (gram[(i, i)] / n).sqrt();
            if rms > 0.0 {
                1.0 / rms
            } else {
                1.0
            }
        })
        .collect();
    let d = scale.len();
    for j in 0..d {
        for i in 0..d {
            gram[(i, j)] *= scale[i] * scale[j];
        }
    }
    for (mut row, s) in rhs.row_iter_mut().zip(&scale) {
        row *= *s;
    }
    let mut weights = solve_gram(gram, rhs, 0.0);
    for (mut row, s) in weights.row_iter_mut().zip(&scale) {
        row *= *s;
    }
    LinearMap {
        weights,
        intercept: RowDVector::zeros(y.ncols()),
    }
}

/// Ridge regression with an intercept: `argmin_{W,b} |X W + 1 b - Y|^2 + alpha |W|^2`
/// (the intercept is not penalized), `x` `[N, D]`, `y` `[N, K]`, `alpha >= 0`.
pub fn ridge(x: &DMatrix<f64>, y: &DMatrix<f64>, alpha: f64) -> LinearMap {
    let x_mean = x.row_mean();
    let y_mean = y.row_mean();
    let mut xc = x.clone();
    for (mut column, &m) in xc.column_iter_mut().zip(x_mean.iter()) {
        column.add_scalar_mut(-m);
    }
    let weights = solve_gram(
        transpose_product(&xc, &xc),
        transpose_product(&xc, y),
        alpha,
    );
    let intercept = y_mean - x_mean * &weights;
    LinearMap { weights, intercept }
}

/// `A^T B` `[D, K]` of `a` `[N, D]` and `b` `[N, K]`, without a transposed copy of `a`.
pub fn transpose_product(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, d) = a.shape();
    assert_eq!(n, b.nrows(), "A^T B needs as many rows in A as in B");
    let k = b.ncols();
    let mut out = DMatrix::zeros(d, k);
    if n == 0 || d == 0 || k == 0 {
        return out;
    }
    // SAFETY: all three matrices are contiguous column-major with the shapes checked above:
    // element (r, c) of a [N, D] lies at r + c N. A^T [D, N] therefore has row stride N and
    // column stride 1; B [N, K] row stride 1, column stride N; the output [D, K] row stride 1,
    // column stride D. Every index dgemm forms stays inside its buffer.
    unsafe {
        matrixmultiply::dgemm(
            d,
            n,
            k,
            1.0,
            a.as_ptr(),
            n as isize,
            1,
            b.as_ptr(),
            1,
            n as isize,
            0.0,
            out.as_mut_ptr(),
            1,
            d as isize,
        );
    }
    out
}

/// `(G + alpha I)^+ B` for a symmetric positive semi-definite Gram matrix `G` `[D, D]` and
/// `B` `[D, K]`.
fn solve_gram(mut gram: DMatrix<f64>, rhs: DMatrix<f64>, alpha: f64) -> DMatrix<f64> {
    for i in 0..gram.nrows() {
        gram[(i, i)] += alpha;
    }
    let eigen = SymmetricEigen::new(gram);
    let largest = eigen.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let cutoff = largest * RELATIVE_EIGEN_CUTOFF;
    let inverse_values = eigen
        .eigenvalues
        .map(|v| if v > cutoff && v > 0.0 { 1.0 / v } else { 0.0 });
    let vectors = &eigen.eigenvectors;
    let mut projected = vectors.transpose() * rhs;
    for (mut row, inv) in projected.row_iter_mut().zip(inverse_values.iter()) {
        row *= *inv;
    }
    vectors * projected
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_data_is_fitted_exactly() {
        let x = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, -1.0]);
        let w = DMatrix::from_row_slice(2, 1, &[3.0, -2.0]);
        let fit = least_squares(&x, &(&x * &w));
        assert!((fit.weights - w).norm() < 1e-12);
        let shifted = (&x * DMatrix::from_row_slice(2, 1, &[3.0, -2.0])).add_scalar(5.0);
        let fit = ridge(&x, &shifted, 0.0);
        assert!((fit.intercept[0] - 5.0).abs() < 1e-12);
        assert!((fit.predict(&x) - shifted).norm() < 1e-11);
    }

    #[test]
    fn transpose_product_is_a_transposed_product() {
        let a = DMatrix::from_fn(9, 4, |i, j| (i as f64 - 2.0 * j as f64).sin());
        let b = DMatrix::from_fn(9, 3, |i, j| (i * j) as f64 + 0.5);
        assert!((transpose_product(&a, &b) - a.transpose() * &b).amax() < 1e-12);
        assert_eq!(
            transpose_product(&a.rows(0, 0).into_owned(), &b.rows(0, 0).into_owned()).shape(),
            (4, 3)
        );
    }

    #[test]
    fn duplicate_columns_give_the_minimum_norm_solution() {
        let x = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, -1.0, -1.0]);
        let y = DMatrix::from_row_slice(3, 1, &[2.0, 4.0, -2.0]);
        let fit = least_squares(&x, &y);
        assert!((fit.weights[0] - 1.0).abs() < 1e-9 && (fit.weights[1] - 1.0).abs() < 1e-9);
    }
}
