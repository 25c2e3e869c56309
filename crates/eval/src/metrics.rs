//! The protocol's error measures between predicted and true poses: MPJPE, MPJPE with the mean
//! shift removed, PMPJPE (similarity alignment, no reflection) and N-MPJPE (scale only),
//! per joint and averaged.

use geometry::align::similarity_align;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Frames per parallel work item; fixed so that sums are reproducible bit for bit.
const CHUNK_FRAMES: usize = 2048;

/// One value of each error measure, in world units (or % of body length where said).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean per-joint position error: mean_j |p_j - g_j|.
    pub mpjpe: f64,
    /// MPJPE after removing each frame's mean shift (the paper's "MPJPE"):
    /// mean_j |(p_j - mean p) - (g_j - mean g)|.
    pub mean_shift_mpjpe: f64,
    /// MPJPE after the optimal similarity (scale, proper rotation, translation) of the
    /// prediction onto the truth, per frame.
    pub pmpjpe: f64,
    /// MPJPE after removing the means and the optimal scale only (Rhodin et al.'s N-MPJPE):
    /// mean_j |s (p_j - mean p) - (g_j - mean g)|, s = <p - mean p, g - mean g> / |p - mean p|^2.
    pub n_mpjpe: f64,
}

impl Metrics {
    fn add(self, other: Metrics) -> Metrics {
        Metrics {
            mpjpe: self.mpjpe + other.mpjpe,
            mean_shift_mpjpe: self.mean_shift_mpjpe + other.mean_shift_mpjpe,
            pmpjpe: self.pmpjpe + other.pmpjpe,
            n_mpjpe: self.n_mpjpe + other.n_mpjpe,
        }
    }

    /// Every value multiplied by `factor`.
    pub fn scaled(self, factor: f64) -> Metrics {
        Metrics {
            mpjpe: self.mpjpe * factor,
            mean_shift_mpjpe: self.mean_shift_mpjpe * factor,
            pmpjpe: self.pmpjpe * factor,
            n_mpjpe: self.n_mpjpe * factor,
        }
    }
}

/// Errors averaged over frames, per joint and over all joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorTable {
    /// Mean over frames of each joint's error, `[J]`.
    pub per_joint: Vec<Metrics>,
    /// Mean over frames and joints.
    pub mean: Metrics,
    /// Number of frames averaged.
    pub frames: usize,
}

/// Per-joint errors of one frame, `prediction` and `truth` `[J]` each.
///
/// Both must be finite. When the predicted joints all coincide, the best similarity and the
/// best scale are 0 and the aligned errors are the true joints' distances to their mean.
pub fn frame_errors(prediction: &[Point3<f64>], truth: &[Point3<f64>]) -> Vec<Metrics> {
    let mut errors = vec![Metrics::default(); prediction.len()];
    frame_errors_into(prediction, truth, &mut errors);
    errors
}

/// [`frame_errors`] into `errors` `[J]`, without allocating.
fn frame_errors_into(prediction: &[Point3<f64>], truth: &[Point3<f64>], errors: &mut [Metrics]) {
    let n = prediction.len() as f64;
    let mean = |points: &[Point3<f64>]| -> Vector3<f64> {
        points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n
    };
    let (pred_mean, true_mean) = (mean(prediction), mean(truth));
    let (mut pred_norm, mut cross) = (0.0, 0.0);
    for (p, g) in prediction.iter().zip(truth) {
        let (pc, gc) = (p.coords - pred_mean, g.coords - true_mean);
        pred_norm += pc.norm_squared();
        cross += pc.dot(&gc);
    }
    let scale = if pred_norm > 0.0 {
        cross / pred_norm
    } else {
        0.0
    };
    let similarity = similarity_align(prediction, truth);
    for ((p, g), e) in prediction.iter().zip(truth).zip(errors) {
        let (pc, gc) = (p.coords - pred_mean, g.coords - true_mean);
        *e = Metrics {
            mpjpe: (p - g).norm(),
            mean_shift_mpjpe: (pc - gc).norm(),
            pmpjpe: match &similarity {
                Some(s) => (s.apply(p) - g).norm(),
                None => gc.norm(),
            },
            n_mpjpe: (scale * pc - gc).norm(),
        };
    }
}

/// Averages [`frame_errors`] over frames: `prediction` and `truth` are `[N * J]` row-major
/// (frame-major), finite, with the same `joints` per frame.
///
/// # Panics
/// When the two lengths differ or are not multiples of `joints` (a caller bug, not bad input).
pub fn score(prediction: &[[f64; 3]], truth: &[[f64; 3]], joints: usize) -> ErrorTable {
    assert_eq!(prediction.len(), truth.len(), "prediction and truth sizes");
    assert!(
        joints > 0 && truth.len().is_multiple_of(joints),
        "whole frames"
    );
    let frames = truth.len() / joints;
    let chunk = CHUNK_FRAMES * joints;
    let partial: Vec<Vec<Metrics>> = prediction
        .par_chunks(chunk)
        .zip(truth.par_chunks(chunk))
        .map(|(pred, gt)| {
            let mut sums = vec![Metrics::default(); joints];
            let mut p = Vec::with_capacity(joints);
            let mut g = Vec::with_capacity(joints);
            let mut errors = vec![Metrics::default(); joints];
            for (pf, gf) in pred.chunks_exact(joints).zip(gt.chunks_exact(joints)) {
                p.clear();
                g.clear();
                p.extend(pf.iter().map(|&v| Point3::from(v)));
                g.extend(gf.iter().map(|&v| Point3::from(v)));
                frame_errors_into(&p, &g, &mut errors);
                for (sum, e) in sums.iter_mut().zip(&errors) {
                    *sum = sum.add(*e);
                }
            }
            sums
        })
        .collect();
    let mut totals = vec![Metrics::default(); joints];
    for sums in partial {
        for (total, s) in totals.iter_mut().zip(sums) {
            *total = total.add(s);
        }
    }
    let per_frame = if frames > 0 {
        1.0 / frames as f64
    } else {
        f64::NAN
    };
    let per_joint: Vec<Metrics> = totals.iter().map(|m| m.scaled(per_frame)).collect();
    let mean = per_joint
        .iter()
        .fold(Metrics::default(), |s, &m| s.add(m))
        .scaled(1.0 / joints as f64);
    ErrorTable {
        per_joint,
        mean,
        frames,
    }
}
