//! Temporal smoothing of predicted 3D keypoint tracks: a zero-phase Butterworth low-pass,
//! each coordinate of each keypoint filtered forward and backward (SciPy's `sosfiltfilt`, the
//! filter Pose2Sim applies to its poses by default: order 4 at 6 Hz). The filter design and
//! the forward-backward pass are the `sci-rs` crate's ports of SciPy's `butter` and
//! `sosfiltfilt` (second-order sections, odd padding, steady-state initial conditions);
//! this crate only cuts the tracks into the runs of frames they hold values in.
//!
//! A missing value (NaN) stays missing: each run of finite values between missing ones is
//! filtered on its own, and a run too short for the filter's padding (at most
//! [`Smoothing::shortest_run`] frames) is left as it is.
//!
//! [`Smoothing::Kalman`] is the other choice ([`kalman`]): a constant-velocity Kalman filter
//! and Rauch-Tung-Striebel smoother with the same -6 dB cut-off, which fills gaps of up to
//! [`kalman::MAX_FILLED_GAP`] missing frames inside a track.

#![warn(missing_docs)]

pub mod kalman;

use sci_rs::signal::filter::design::{
    butter_dyn, DigitalFilter, FilterBandType, FilterOutputType, Sos,
};
use sci_rs::signal::filter::sosfiltfilt_dyn;
use serde::{Deserialize, Serialize};

/// Pose2Sim's default cut-off frequency, Hz.
pub const DEFAULT_CUTOFF_HZ: f64 = 6.0;

/// Pose2Sim's default filter order.
pub const DEFAULT_ORDER: usize = 4;

/// How a predicted track is smoothed over time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Smoothing {
    /// As the network predicted it, frame by frame.
    #[default]
    None,
    /// A zero-phase Butterworth low-pass of `order` (even, 2 to 8) at `cutoff_hz`.
    Butterworth {
        /// The -3 dB frequency of each pass (the forward-backward pair is -6 dB there), Hz.
        cutoff_hz: f64,
        /// The order of each pass.
        order: usize,
    },
    /// A constant-velocity Kalman smoother (forward filter, Rauch-Tung-Striebel backward
    /// pass) whose gain is 0.5 at `cutoff_hz`; fills short gaps.
    Kalman {
        /// The frequency where the gain is 0.5 (-6 dB), Hz.
        cutoff_hz: f64,
    },
}

/// Why a smoothing cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SmoothError {
    /// The cut-off is not between 0 and the Nyquist frequency of the recording.
    #[error(
        "a smoothing cut-off of {cutoff_hz} Hz needs to lie between 0 and half the frame \
         rate ({fps} fps: below {} Hz)",
        fps / 2.0
    )]
    Cutoff {
        /// The cut-off asked for, Hz.
        cutoff_hz: f64,
        /// The recording's frame rate.
        fps: f64,
    },
    /// The order is not one of 2, 4, 6, 8.
    #[error("a Butterworth order of {0} is not one of 2, 4, 6, 8")]
    Order(usize),
    /// The positions are not whole frames of `joints` keypoints.
    #[error("{positions} positions are not whole frames of {joints} keypoints")]
    Shape {
        /// Positions given.
        positions: usize,
        /// Keypoints per frame.
        joints: usize,
    },
}

impl Smoothing {
    /// Pose2Sim's default: order 4 at 6 Hz.
    pub fn butterworth() -> Smoothing {
        Smoothing::Butterworth {
            cutoff_hz: DEFAULT_CUTOFF_HZ,
            order: DEFAULT_ORDER,
        }
    }

    /// True for [`Smoothing::None`].
    pub fn is_none(&self) -> bool {
        *self == Smoothing::None
    }

    /// Checks the smoothing suits a recording at `fps` frames per second.
    pub fn check(&self, fps: f64) -> Result<(), SmoothError> {
        match *self {
            Smoothing::None => Ok(()),
            Smoothing::Kalman { cutoff_hz } => {
                if !(cutoff_hz > 0.0 && cutoff_hz < fps / 2.0) {
                    return Err(SmoothError::Cutoff { cutoff_hz, fps });
                }
                Ok(())
            }
            Smoothing::Butterworth { cutoff_hz, order } => {
                if !matches!(order, 2 | 4 | 6 | 8) {
                    return Err(SmoothError::Order(order));
                }
                if !(cutoff_hz > 0.0 && cutoff_hz < fps / 2.0) {
                    return Err(SmoothError::Cutoff { cutoff_hz, fps });
                }
                Ok(())
            }
        }
    }

    /// The longest run of frames left unfiltered (the Butterworth filter's padding, SciPy's
    /// default `padlen` of three times its taps; a lone frame for the Kalman smoother); 0
    /// without smoothing.
    pub fn shortest_run(&self) -> usize {
        match *self {
            Smoothing::None => 0,
            Smoothing::Kalman { .. } => 1,
            Smoothing::Butterworth { order, .. } => 3 * (order + 1),
        }
    }

    /// Smooths `positions` `[T * J]` (row-major: frame, then keypoint) of a recording at
    /// `fps` in place, every coordinate of every keypoint over time.
    pub fn apply(
        &self,
        positions: &mut [[f64; 3]],
        joints: usize,
        fps: f64,
    ) -> Result<(), SmoothError> {
        self.check(fps)?;
        if joints == 0 || !positions.len().is_multiple_of(joints) {
            return Err(SmoothError::Shape {
                positions: positions.len(),
                joints,
            });
        }
        let sections = match *self {
            Smoothing::None => return Ok(()),
            Smoothing::Butterworth { cutoff_hz, order } => sections(order, cutoff_hz, fps),
            Smoothing::Kalman { .. } => Vec::new(),
        };
        let frames = positions.len() / joints;
        let mut series = vec![0.0; frames];
        for coordinate in 0..joints * 3 {
            let (joint, axis) = (coordinate / 3, coordinate % 3);
            for (t, value) in series.iter_mut().enumerate() {
                *value = positions[t * joints + joint][axis];
            }
            match *self {
                Smoothing::Kalman { cutoff_hz } => {
                    kalman::smooth_series(&mut series, fps, cutoff_hz)
                }
                _ => self.filter_runs(&mut series, &sections),
            }
            for (t, &value) in series.iter().enumerate() {
                positions[t * joints + joint][axis] = value;
            }
        }
        Ok(())
    }

    /// Filters every run of finite values of `series` longer than [`Self::shortest_run`].
    fn filter_runs(&self, series: &mut [f64], sections: &[Sos<f64>]) {
        let mut start = 0;
        while start < series.len() {
            if !series[start].is_finite() {
                start += 1;
                continue;
            }
            let end = series[start..]
                .iter()
                .position(|v| !v.is_finite())
                .map_or(series.len(), |n| start + n);
            let run = &mut series[start..end];
            if run.len() > self.shortest_run() {
                let filtered = sosfiltfilt_dyn(run.iter(), sections);
                run.copy_from_slice(&filtered);
            }
            start = end;
        }
    }
}

/// The second-order sections of a digital Butterworth low-pass (SciPy's `butter(order,
/// cutoff_hz, fs=fps, output='sos')`).
fn sections(order: usize, cutoff_hz: f64, fps: f64) -> Vec<Sos<f64>> {
    let design = butter_dyn(
        order,
        vec![cutoff_hz],
        Some(FilterBandType::Lowpass),
        Some(false),
        Some(FilterOutputType::Sos),
        Some(fps),
    );
    match design {
        DigitalFilter::Sos(filter) => filter.sos,
        _ => unreachable!("butter_dyn returns the output type asked for"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One keypoint's track along x: a ramp with a zigzag on it.
    fn zigzag(frames: usize) -> Vec<[f64; 3]> {
        (0..frames)
            .map(|t| [t as f64 + if t % 2 == 0 { 3.0 } else { -3.0 }, 0.0, 0.0])
            .collect()
    }

    #[test]
    fn a_missing_value_stays_missing_and_splits_the_track_into_runs_filtered_apart() {
        let smoothing = Smoothing::butterworth();
        let mut whole = zigzag(40);
        smoothing.apply(&mut whole[..30], 1, 30.0).unwrap();
        let mut split = zigzag(40);
        split[30] = [f64::NAN; 3];
        smoothing.apply(&mut split, 1, 30.0).unwrap();
        assert!(split[30].iter().all(|v| v.is_nan()));
        for t in 0..30 {
            assert_eq!(split[t], whole[t], "frame {t}: the first run as if alone");
        }
        // The 9 frames after the gap are no more than the filter's padding: as predicted.
        assert_eq!(smoothing.shortest_run(), 15);
        assert_eq!(&split[31..], &zigzag(40)[31..]);
        assert!((whole[10][0] - 10.0).abs() < 1.0, "{:?}", whole[10]);
    }

    #[test]
    fn no_smoothing_changes_nothing_and_bad_settings_are_refused() {
        let mut track = zigzag(20);
        Smoothing::None.apply(&mut track, 1, 30.0).unwrap();
        assert_eq!(track, zigzag(20));
        let at = |cutoff_hz: f64, order: usize| Smoothing::Butterworth { cutoff_hz, order };
        assert_eq!(
            at(15.0, 4).check(30.0),
            Err(SmoothError::Cutoff {
                cutoff_hz: 15.0,
                fps: 30.0
            })
        );
        assert!(at(0.0, 4).check(30.0).is_err() && at(f64::NAN, 4).check(30.0).is_err());
        assert_eq!(at(6.0, 3).check(30.0), Err(SmoothError::Order(3)));
        let shape = Smoothing::butterworth().apply(&mut track[..19], 2, 30.0);
        assert_eq!(
            shape,
            Err(SmoothError::Shape {
                positions: 19,
                joints: 2
            })
        );
        assert!(at(14.9, 8).check(30.0).is_ok());
        let kalman = |cutoff_hz: f64| Smoothing::Kalman { cutoff_hz };
        assert!(kalman(14.9).check(30.0).is_ok());
        assert!(kalman(15.0).check(30.0).is_err() && kalman(0.0).check(30.0).is_err());
        let message = at(15.0, 4).check(30.0).unwrap_err().to_string();
        assert!(message.contains("below 15 Hz"), "{message}");
    }

    proptest::proptest! {
        #[test]
        fn a_track_at_rest_stays_at_rest(value in -1e4f64..1e4, frames in 16usize..80) {
            let mut track = vec![[value, -value, 0.5 * value]; frames];
            Smoothing::butterworth().apply(&mut track, 1, 30.0).unwrap();
            for point in track {
                proptest::prop_assert!((point[0] - value).abs() < 1e-9 * value.abs().max(1.0));
                proptest::prop_assert!((point[1] + value).abs() < 1e-9 * value.abs().max(1.0));
            }
        }
    }
}
