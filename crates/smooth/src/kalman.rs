//! The Kalman smoother: each coordinate of a track as a constant-velocity process (white
//! acceleration noise) seen with white noise, filtered forward and smoothed backward
//! (Rauch-Tung-Striebel) by the `adskalman` crate, which also carries the estimate across
//! missing frames.
//!
//! Only the ratio of the process noise q to the measurement noise R shapes the smoothed track,
//! and that ratio is set from a cut-off frequency: the smoother of this model is the cubic
//! smoothing spline, whose gain at angular frequency w is 1 / (1 + R dt w^4 / q) (the Wiener
//! filter of a twice-integrated white noise in white noise), so q = R dt w_c^4 puts its -6 dB
//! point at the cut-off w_c = 2 pi f_c, where the zero-phase Butterworth pair of the same
//! cut-off is -6 dB too. A straight line passes unchanged. The start is diffuse (a prior far
//! wider than the noise), so the first frames are not pulled towards any value.

use adskalman::{
    KalmanFilterNoControl, ObservationModel, StateAndCovariance, TransitionModelLinearNoControl,
};
use nalgebra::{Matrix1, Matrix1x2, Matrix2, Matrix2x1, Vector1, Vector2};

/// The longest run of missing frames inside a track that the smoother fills (Pose2Sim's
/// default for its interpolation); a longer gap splits the track into runs smoothed apart.
pub const MAX_FILLED_GAP: usize = 10;

/// Measurement variance (in the track's units squared; only q / R matters).
const MEASUREMENT_VARIANCE: f64 = 1.0;

/// The diffuse start's variance, in units of the measurement variance (per second squared
/// for the velocity).
const DIFFUSE: f64 = 1e8;

/// Position and velocity, moved by white acceleration noise of spectral density `q`.
struct ConstantVelocity {
    f: Matrix2<f64>,
    ft: Matrix2<f64>,
    q: Matrix2<f64>,
}

impl ConstantVelocity {
    fn new(dt: f64, q: f64) -> ConstantVelocity {
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let (t3, t2) = (dt * dt * dt / 3.0, dt * dt / 2.0);
        ConstantVelocity {
            f,
            ft: f.transpose(),
            q: Matrix2::new(t3, t2, t2, dt) * q,
        }
    }
}

impl TransitionModelLinearNoControl<f64, nalgebra::U2> for ConstantVelocity {
    fn F(&self) -> &Matrix2<f64> {
        &self.f
    }
    fn FT(&self) -> &Matrix2<f64> {
        &self.ft
    }
    fn Q(&self) -> &Matrix2<f64> {
        &self.q
    }
}

/// The position, seen with noise of variance [`MEASUREMENT_VARIANCE`].
struct PositionSeen {
    h: Matrix1x2<f64>,
    ht: Matrix2x1<f64>,
    r: Matrix1<f64>,
}

impl ObservationModel<f64, nalgebra::U2, nalgebra::U1> for PositionSeen {
    fn H(&self) -> &Matrix1x2<f64> {
        &self.h
    }
    fn HT(&self) -> &Matrix2x1<f64> {
        &self.ht
    }
    fn R(&self) -> &Matrix1<f64> {
        &self.r
    }
}

/// Smooths `series` (one coordinate over time at `fps`) in place with its -6 dB point at
/// `cutoff_hz`: missing values (NaN) inside runs of at most [`MAX_FILLED_GAP`] frames are
/// filled; longer gaps, and those before the first and after the last value, stay missing.
pub fn smooth_series(series: &mut [f64], fps: f64, cutoff_hz: f64) {
    let dt = 1.0 / fps;
    let w = 2.0 * std::f64::consts::PI * cutoff_hz;
    let motion = ConstantVelocity::new(dt, MEASUREMENT_VARIANCE * dt * w.powi(4));
    let seen = PositionSeen {
        h: Matrix1x2::new(1.0, 0.0),
        ht: Matrix2x1::new(1.0, 0.0),
        r: Matrix1::new(MEASUREMENT_VARIANCE),
    };
    let filter = KalmanFilterNoControl::new(&motion, &seen);
    for run in runs(series) {
        let part = &mut series[run];
        let observations: Vec<Vector1<f64>> = part.iter().map(|&v| Vector1::new(v)).collect();
        let start = StateAndCovariance::new(
            Vector2::new(part[0], 0.0),
            Matrix2::new(1.0, 0.0, 0.0, fps * fps) * (DIFFUSE * MEASUREMENT_VARIANCE),
        );
        // The filter fails only on a covariance that is not positive definite, which this
        // model's never is; the run is then left as predicted.
        if let Ok(smoothed) = filter.smooth(&start, &observations) {
            for (value, estimate) in part.iter_mut().zip(&smoothed) {
                *value = estimate.state()[0];
            }
        }
    }
}

/// The runs of `series` to smooth: from a finite value to a finite value, across gaps of at
/// most [`MAX_FILLED_GAP`] missing values, and of two frames or more.
fn runs(series: &[f64]) -> Vec<std::ops::Range<usize>> {
    let finite: Vec<usize> = (0..series.len())
        .filter(|&t| series[t].is_finite())
        .collect();
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..=finite.len() {
        let split = i == finite.len() || finite[i] - finite[i - 1] > MAX_FILLED_GAP + 1;
        if split {
            if i - start >= 2 {
                runs.push(finite[start]..finite[i - 1] + 1);
            }
            start = i;
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gain of the smoother at `hz` on a long sinusoid at 30 fps, measured in its middle.
    fn gain(hz: f64, cutoff_hz: f64) -> f64 {
        let fps = 30.0;
        let wave = |t: usize| (2.0 * std::f64::consts::PI * hz * t as f64 / fps).sin();
        let mut series: Vec<f64> = (0..3000).map(wave).collect();
        smooth_series(&mut series, fps, cutoff_hz);
        let middle = 1000..2000;
        let power = |f: &dyn Fn(usize) -> f64| middle.clone().map(|t| f(t) * f(t)).sum::<f64>();
        (power(&|t| series[t]) / power(&wave)).sqrt()
    }

    #[test]
    fn the_gain_is_the_smoothing_spline_s_half_at_the_cut_off() {
        // 1 / (1 + (f / f_c)^4): 0.5 at the cut-off, 0.941 at half of it, 0.0588 at twice.
        for (hz, expected) in [(3.0, 0.5), (1.5, 1.0 / 1.0625), (6.0, 1.0 / 17.0)] {
            let measured = gain(hz, 3.0);
            assert!(
                (measured - expected).abs() < 0.02 * expected.max(0.1),
                "{hz} Hz: gain {measured}, the spline's {expected}"
            );
        }
    }

    #[test]
    fn a_straight_line_passes_and_short_gaps_are_filled_on_it() {
        let line = |t: usize| 250.0 - 3.5 * t as f64;
        let mut series: Vec<f64> = (0..60).map(line).collect();
        for t in [0, 1, 20, 21, 22, 23, 24, 59] {
            series[t] = f64::NAN;
        }
        smooth_series(&mut series, 60.0, 6.0);
        assert!(series[0].is_nan() && series[1].is_nan() && series[59].is_nan());
        for (t, value) in series.iter().enumerate().take(59).skip(2) {
            assert!(
                (value - line(t)).abs() < 1e-6,
                "frame {t}: {value} against {}",
                line(t)
            );
        }
    }

    #[test]
    fn long_gaps_split_the_track_and_single_frames_stay() {
        let mut series = vec![f64::NAN; 40];
        series[3] = 7.0;
        for value in &mut series[20..30] {
            *value = 1.0;
        }
        smooth_series(&mut series, 30.0, 6.0);
        assert_eq!(series[3], 7.0, "one frame alone is left as it is");
        assert!(
            series[4..20].iter().all(|v| v.is_nan()),
            "a gap of 16 frames stays"
        );
        assert!(series[20..30].iter().all(|v| (v - 1.0).abs() < 1e-9));
        assert_eq!(runs(&series), vec![20..30]);
    }
}
