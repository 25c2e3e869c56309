//! The regressors: numpy reference fits (tools/gen_eval_fixtures.py) and recovery of a known
//! linear map from noisy data.

use approx::assert_relative_eq;
use eval::regress::{least_squares, ridge, MlpOptions, Regressor};
use geometry::nalgebra::DMatrix;
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    x: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    x_test: Vec<Vec<f64>>,
    alpha: f64,
    lstsq_weights: Vec<Vec<f64>>,
    lstsq_test: Vec<Vec<f64>>,
    ridge_weights: Vec<Vec<f64>>,
    ridge_intercept: Vec<f64>,
    ridge_test: Vec<Vec<f64>>,
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let flat: Vec<f64> = rows.concat();
    DMatrix::from_row_slice(rows.len(), rows[0].len(), &flat)
}

fn case() -> Case {
    serde_json::from_str(include_str!("fixtures/regression_case.json")).expect("fixture parses")
}

fn assert_close(a: &DMatrix<f64>, b: &DMatrix<f64>, tolerance: f64) {
    assert_eq!(a.shape(), b.shape());
    let scale = b.amax().max(1.0);
    assert!(
        (a - b).amax() <= tolerance * scale,
        "max difference {}",
        (a - b).amax()
    );
}

#[test]
fn least_squares_matches_numpy_lstsq() {
    let c = case();
    let fit = least_squares(&matrix(&c.x), &matrix(&c.y));
    assert_close(&fit.weights, &matrix(&c.lstsq_weights), 1e-10);
    assert!(fit.intercept.iter().all(|&b| b == 0.0));
    assert_close(
        &fit.predict(&matrix(&c.x_test)),
        &matrix(&c.lstsq_test),
        1e-10,
    );
}

#[test]
fn ridge_matches_the_closed_form_with_intercept() {
    let c = case();
    let fit = ridge(&matrix(&c.x), &matrix(&c.y), c.alpha);
    assert_close(&fit.weights, &matrix(&c.ridge_weights), 1e-10);
    for (b, expected) in fit.intercept.iter().zip(&c.ridge_intercept) {
        assert_relative_eq!(*b, *expected, max_relative = 1e-10);
    }
    assert_close(
        &fit.predict(&matrix(&c.x_test)),
        &matrix(&c.ridge_test),
        1e-10,
    );
}

/// Deterministic standard-normal samples (SplitMix64 + Box-Muller).
fn normals(count: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let (u, v) = (uniform().max(1e-300), uniform());
            (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        })
        .collect()
}

struct Problem {
    x: DMatrix<f64>,
    y: DMatrix<f64>,
    x_test: DMatrix<f64>,
    y_test_clean: DMatrix<f64>,
    weights: DMatrix<f64>,
}

const NOISE: f64 = 0.5;

/// y = x W (+ bias) + noise, `n` train rows, `d` -> `k` dims.
fn problem(n: usize, d: usize, k: usize, bias: f64) -> Problem {
    let weights = DMatrix::from_vec(d, k, normals(d * k, 1));
    let x = DMatrix::from_vec(n, d, normals(n * d, 2)) * 10.0;
    let x_test = DMatrix::from_vec(200, d, normals(200 * d, 3)) * 10.0;
    let noise = DMatrix::from_vec(n, k, normals(n * k, 4)) * NOISE;
    Problem {
        y: (&x * &weights).add_scalar(bias) + noise,
        y_test_clean: (&x_test * &weights).add_scalar(bias),
        x,
        x_test,
        weights,
    }
}

fn rms(m: &DMatrix<f64>) -> f64 {
    (m.norm_squared() / m.len() as f64).sqrt()
}

#[test]
fn least_squares_recovers_a_known_map_from_noisy_data() {
    let p = problem(2000, 12, 9, 0.0);
    let fit = Regressor::Linear.fit(&p.x, &p.y);
    let eval::regress::Fitted::Linear(map) = &fit else {
        panic!("linear regressor gives a linear map");
    };
    // Standard error of each weight ~ noise / (sqrt(n) * std(x)) = 0.5 / (44.7 * 10) ~ 1e-3.
    assert!((&map.weights - &p.weights).amax() < 6e-3);
    assert!(rms(&(fit.predict(&p.x_test) - &p.y_test_clean)) < 0.1 * NOISE);
}

#[test]
fn ridge_recovers_a_known_map_and_intercept() {
    let p = problem(2000, 12, 9, 25.0);
    let fit = ridge(&p.x, &p.y, 1.0);
    assert!((&fit.weights - &p.weights).amax() < 6e-3);
    assert!(fit.intercept.iter().all(|b| (b - 25.0).abs() < 0.1));
    // Without an intercept the same data cannot be fitted.
    let biased = least_squares(&p.x, &p.y);
    assert!(rms(&(biased.predict(&p.x_test) - &p.y_test_clean)) > 10.0 * NOISE);
}

#[test]
fn the_mlp_learns_a_known_linear_map_to_the_noise_level() {
    let p = problem(1000, 6, 4, 3.0);
    let options = MlpOptions {
        steps: 1500,
        ..MlpOptions::default()
    };
    let fit = Regressor::Mlp(options).fit(&p.x, &p.y);
    let test_error = rms(&(fit.predict(&p.x_test) - &p.y_test_clean));
    let signal = rms(&p.y_test_clean.add_scalar(-3.0));
    // The clean targets have RMS ~ 25; the fit must be within the noise level of them.
    assert!(signal > 10.0, "signal {signal}");
    assert!(
        test_error < NOISE,
        "test RMS error {test_error} vs noise {NOISE}"
    );
}
