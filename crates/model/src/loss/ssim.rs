//! The reconstruction target S(I_t, I_t+k) = blur(1 - SSIM contrast-structure map): local
//! statistics under an 11x11 Gaussian window (sigma 1.5, zero padding), the structure term
//! (2 s_xy + C2) / (s_x^2 + s_y^2 + C2) per colour channel averaged, then a Gaussian blur.

use tch::{Kind, Tensor};

/// C2 = (0.03 L)^2 for images in [0, 1] (Wang et al. 2004).
const C2: f64 = 0.03 * 0.03;

/// Normalized 1D Gaussian weights of odd length `size`.
pub fn gaussian_weights(size: usize, sigma: f64) -> Vec<f64> {
    let half = (size / 2) as f64;
    let raw: Vec<f64> = (0..size)
        .map(|i| (-((i as f64 - half).powi(2)) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = raw.iter().sum();
    raw.into_iter().map(|w| w / total).collect()
}

/// Depthwise 2D Gaussian filter of `[M, C, H, W]` (zero padding, same size), applied as
/// two 1D passes (the kernel is separable).
fn gaussian_filter(x: &Tensor, size: usize, sigma: f64) -> Tensor {
    let channels = x.size()[1];
    let g = Tensor::from_slice(&gaussian_weights(size, sigma))
        .to_kind(x.kind())
        .to_device(x.device());
    let k = size as i64;
    let pad = k / 2;
    let rows = g.view([1, 1, 1, k]).repeat([channels, 1, 1, 1]);
    let columns = g.view([1, 1, k, 1]).repeat([channels, 1, 1, 1]);
    x.conv2d(&rows, None::<Tensor>, [1, 1], [0, pad], [1, 1], channels)
        .conv2d(&columns, None::<Tensor>, [1, 1], [pad, 0], [1, 1], channels)
}

/// The target for images `[M, 3, H, W]` in [0, 1] -> `[M, 1, H, W]`.
pub fn structure_target(
    a: &Tensor,
    b: &Tensor,
    window: usize,
    sigma: f64,
    blur_sigma: f64,
) -> Tensor {
    let mean = |x: &Tensor| gaussian_filter(x, window, sigma);
    let (mu_a, mu_b) = (mean(a), mean(b));
    let var_a = mean(&(a * a)) - &mu_a * &mu_a;
    let var_b = mean(&(b * b)) - &mu_b * &mu_b;
    let cov = mean(&(a * b)) - &mu_a * &mu_b;
    let structure = (cov * 2.0 + C2) / (var_a + var_b + C2);
    let dissimilarity = 1.0 - structure.mean_dim(1, true, a.kind());
    let blur_size = 2 * (3.0 * blur_sigma).ceil() as usize + 1;
    gaussian_filter(&dissimilarity, blur_size, blur_sigma)
}

/// Frames `[N, V, 3, H, W]` at t and t+k -> target `[N, V, 1, H, W]`, without autograd.
pub fn frame_pair_target(
    t: &Tensor,
    tk: &Tensor,
    window: usize,
    sigma: f64,
    blur_sigma: f64,
) -> Tensor {
    let _guard = tch::no_grad_guard();
    let s = t.size();
    let flat = |x: &Tensor| {
        x.reshape([s[0] * s[1], s[2], s[3], s[4]])
            .to_kind(Kind::Float)
    };
    structure_target(&flat(t), &flat(tk), window, sigma, blur_sigma)
        .view([s[0], s[1], 1, s[3], s[4]])
}
