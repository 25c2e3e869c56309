//! Colour augmentation of training pairs (ours, not the paper's): one random brightness,
//! contrast, saturation and hue change per sample, the same for its two frames and all its
//! views, so the motion between the frames and the agreement between the views are kept
//! while the subject's coat and the light change from sample to sample.

use data::rng::Rng;
use preset::train::ColourJitter;
use tch::{Kind, Tensor};

/// BT.601 luma weights of R, G and B.
const LUMA: [f64; 3] = [0.299, 0.587, 0.114];

/// One sample's colour change: `pixel -> clamp(matrix * pixel + offset, 0, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourChange {
    /// Row-major 3 x 3 matrix acting on (R, G, B).
    pub matrix: [[f64; 3]; 3],
    /// Added after the matrix.
    pub offset: [f64; 3],
}

/// The changes of the `samples` samples of training step `step` (0-based) of a run seeded
/// `seed` within the ranges of `jitter`: a function of (seed, step) alone, so a resumed run
/// draws the same.
pub fn draw(jitter: &ColourJitter, seed: u64, step: u64, samples: usize) -> Vec<ColourChange> {
    let mut rng = Rng::new(seed).fork(COLOUR_STREAM).fork(step);
    (0..samples)
        .map(|_| {
            let mut spread = |range: f64| rng.range(-range, range);
            let (b, c, s, h) = (
                1.0 + spread(jitter.brightness),
                1.0 + spread(jitter.contrast),
                1.0 + spread(jitter.saturation),
                spread(jitter.hue),
            );
            ColourChange::from_factors(b, c, s, h)
        })
        .collect()
}

/// Sub-stream of the run's seed for colour changes (independent of the pair sampler's).
const COLOUR_STREAM: u64 = 0xC0_10_0E;

impl ColourChange {
    /// Brightness `b`, then contrast `c` about mid-grey, then saturation `s` about the luma,
    /// then a rotation of `h` turns about the grey axis (it keeps grey pixels grey).
    pub fn from_factors(b: f64, c: f64, s: f64, h: f64) -> ColourChange {
        let identity = ColourChange {
            matrix: scaled_identity(1.0),
            offset: [0.0; 3],
        };
        let brightness = ColourChange {
            matrix: scaled_identity(b),
            offset: [0.0; 3],
        };
        let contrast = ColourChange {
            matrix: scaled_identity(c),
            offset: [0.5 * (1.0 - c); 3],
        };
        let saturation = ColourChange {
            matrix: std::array::from_fn(|i| {
                std::array::from_fn(|j| s * f64::from(i == j) + (1.0 - s) * LUMA[j])
            }),
            offset: [0.0; 3],
        };
        let hue = ColourChange {
            matrix: grey_axis_rotation(h * std::f64::consts::TAU),
            offset: [0.0; 3],
        };
        [brightness, contrast, saturation, hue]
            .iter()
            .fold(identity, |done, next| next.after(&done))
    }

    /// This change applied after `first`.
    fn after(&self, first: &ColourChange) -> ColourChange {
        let m = &self.matrix;
        ColourChange {
            matrix: std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| m[i][k] * first.matrix[k][j]).sum())
            }),
            offset: std::array::from_fn(|i| {
                (0..3).map(|k| m[i][k] * first.offset[k]).sum::<f64>() + self.offset[i]
            }),
        }
    }
}

fn scaled_identity(x: f64) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| x * f64::from(i == j)))
}

/// Rotation by `angle` radians about the unit grey axis (1, 1, 1) / sqrt(3) (Rodrigues).
fn grey_axis_rotation(angle: f64) -> [[f64; 3]; 3] {
    let u = 1.0 / 3f64.sqrt();
    let (sin, cos) = angle.sin_cos();
    // [u]_x for u = (u, u, u): the cross-product matrix.
    let cross = [[0.0, -u, u], [u, 0.0, -u], [-u, u, 0.0]];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| cos * f64::from(i == j) + sin * cross[i][j] + (1.0 - cos) * u * u)
    })
}

/// `frames` (`[N, V, 3, S, S]` in [0, 1]) with sample n changed by `changes[n]` in every view.
pub fn apply(frames: &Tensor, changes: &[ColourChange]) -> Tensor {
    let n = changes.len() as i64;
    let matrices: Vec<f32> = changes
        .iter()
        .flat_map(|c| c.matrix.into_iter().flatten())
        .map(|x| x as f32)
        .collect();
    let offsets: Vec<f32> = changes
        .iter()
        .flat_map(|c| c.offset)
        .map(|x| x as f32)
        .collect();
    let device = frames.device();
    let matrices = Tensor::from_slice(&matrices)
        .view([n, 3, 3])
        .to_device(device);
    let offsets = Tensor::from_slice(&offsets)
        .view([n, 1, 3, 1, 1])
        .to_device(device);
    (Tensor::einsum(
        "nij,nvjhw->nvihw",
        &[&matrices, &frames.to_kind(Kind::Float)],
        None::<&[i64]>,
    ) + offsets)
        .clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn colour(change: &ColourChange, rgb: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            ((0..3).map(|j| change.matrix[i][j] * rgb[j]).sum::<f64>() + change.offset[i])
                .clamp(0.0, 1.0)
        })
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn each_property_changes_a_colour_by_its_known_answer() {
        let rgb = [0.6, 0.3, 0.2];
        let luma = 0.299 * 0.6 + 0.587 * 0.3 + 0.114 * 0.2;
        assert!(close(
            colour(&ColourChange::from_factors(1.0, 1.0, 1.0, 0.0), rgb),
            rgb
        ));
        assert!(close(
            colour(&ColourChange::from_factors(1.5, 1.0, 1.0, 0.0), rgb),
            [0.9, 0.45, 0.3]
        ));
        assert!(close(
            colour(&ColourChange::from_factors(1.0, 0.5, 1.0, 0.0), rgb),
            [0.55, 0.4, 0.35]
        ));
        assert!(close(
            colour(&ColourChange::from_factors(1.0, 1.0, 0.0, 0.0), rgb),
            [luma; 3]
        ));
        // A third of a turn about the grey axis moves red to green, green to blue, blue to red.
        assert!(close(
            colour(&ColourChange::from_factors(1.0, 1.0, 1.0, 1.0 / 3.0), rgb),
            [0.2, 0.6, 0.3]
        ));
        // Grey stays grey under any hue and saturation change; contrast after brightness.
        let grey = colour(&ColourChange::from_factors(1.0, 1.0, 1.7, 0.21), [0.4; 3]);
        assert!(close(grey, [0.4; 3]));
        assert!(close(
            colour(&ColourChange::from_factors(2.0, 0.5, 1.0, 0.0), [0.2; 3]),
            [0.45; 3]
        ));
    }

    #[test]
    fn draws_depend_on_seed_and_step_only_and_stay_in_range() {
        let jitter = ColourJitter {
            brightness: 0.3,
            contrast: 0.2,
            saturation: 0.4,
            hue: 0.05,
        };
        assert_eq!(draw(&jitter, 3, 17, 4), draw(&jitter, 3, 17, 4));
        assert_ne!(draw(&jitter, 3, 17, 4), draw(&jitter, 3, 18, 4));
        assert_ne!(draw(&jitter, 3, 17, 4), draw(&jitter, 4, 17, 4));
        let changes = draw(&jitter, 3, 17, 4);
        assert_ne!(changes[0], changes[1]);
        for change in draw(&jitter, 0, 5, 200) {
            // Grey stays grey; brightness moves it by at most 0.15, contrast scales that by
            // at most 1.2 about 0.5.
            let [r, g, b] = colour(&change, [0.5; 3]);
            assert!((r - g).abs() < 1e-9 && (g - b).abs() < 1e-9);
            assert!((0.5 - r).abs() <= 0.18 + 1e-9, "{r}");
        }
        let off = ColourJitter::default();
        assert!(draw(&off, 0, 0, 3)
            .iter()
            .all(|c| close(colour(c, [0.6, 0.3, 0.2]), [0.6, 0.3, 0.2])));
    }

    #[test]
    fn a_sample_changes_alike_in_every_view_and_each_sample_by_its_own_change() {
        let pixel = [0.6f32, 0.3, 0.2];
        // Two samples, two identical views each, 2 x 2 pixels of one colour.
        let frames = Tensor::from_slice(&pixel)
            .view([1, 1, 3, 1, 1])
            .expand([2, 2, 3, 2, 2], false)
            .contiguous();
        let changes = [
            ColourChange::from_factors(1.5, 1.0, 1.0, 0.0),
            ColourChange::from_factors(1.0, 1.0, 1.0, 1.0 / 3.0),
        ];
        let out = apply(&frames, &changes);
        assert_eq!(out.size(), vec![2, 2, 3, 2, 2]);
        let expected = [[0.9f32, 0.45, 0.3], [0.2, 0.6, 0.3]];
        for (n, rgb) in expected.iter().enumerate() {
            for v in 0..2 {
                for (c, &want) in rgb.iter().enumerate() {
                    let got = out.get(n as i64).get(v).get(c as i64);
                    let max = (got - f64::from(want)).abs().max().double_value(&[]);
                    assert!(max < 1e-6, "sample {n} view {v} channel {c}: off by {max}");
                }
            }
        }
        let bright = [ColourChange::from_factors(1.9, 1.0, 1.0, 0.0); 2];
        assert_eq!(apply(&frames, &bright).max().double_value(&[]), 1.0);
    }
}
