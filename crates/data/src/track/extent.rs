//! Where tracks live on disk and what a dataset's tracks say about the room: the box the
//! subject's centre covered, for a reconstruction cube placed without labels.

use super::SubjectTrack;
use std::path::{Path, PathBuf};

/// The track file of `session` in the folder `dir`: `<session>.csv`, with the `/` of nested
/// session names (`S9/Walking-1`) written as `__`.
pub fn track_path(dir: &Path, session: &str) -> PathBuf {
    dir.join(format!("{}.csv", session.replace('/', "__")))
}

/// Over `tracks`: the 1st..99th percentile box of the measured centres (frames with a
/// confidence above 0), and the median of the tracks' suggested cube sides; `None` when no
/// frame was measured.
pub fn motion_extent(tracks: &[SubjectTrack]) -> Option<([f64; 3], [f64; 3], f64)> {
    let mut axes: [Vec<f64>; 3] = Default::default();
    for track in tracks {
        for (centre, &confidence) in track.centres.iter().zip(&track.confidence) {
            if confidence > 0.0 && centre.iter().all(|v| v.is_finite()) {
                for (axis, v) in axes.iter_mut().zip(centre) {
                    axis.push(*v);
                }
            }
        }
    }
    if axes[0].is_empty() {
        return None;
    }
    let (mut min, mut max) = ([0.0; 3], [0.0; 3]);
    for (a, axis) in axes.iter_mut().enumerate() {
        axis.sort_by(f64::total_cmp);
        let at = |q: f64| axis[((axis.len() - 1) as f64 * q).round() as usize];
        (min[a], max[a]) = (at(0.01), at(0.99));
    }
    let mut sides: Vec<f64> = tracks
        .iter()
        .map(|t| t.suggested_side)
        .filter(|s| s.is_finite() && *s > 0.0)
        .collect();
    sides.sort_by(f64::total_cmp);
    let body_side = sides.get(sides.len() / 2).copied().unwrap_or(0.0);
    Some((min, max, body_side))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(centres: Vec<[f64; 3]>, confidence: Vec<f64>, side: f64) -> SubjectTrack {
        SubjectTrack {
            session: "s".into(),
            frames: (0..centres.len()).collect(),
            measured: confidence.iter().filter(|&&c| c > 0.0).count(),
            processed: centres.len(),
            centres,
            confidence,
            size: side / 2.0,
            suggested_side: side,
            extent_min: [0.0; 3],
            extent_max: [0.0; 3],
            frame_step: 1,
        }
    }

    #[test]
    fn the_box_covers_the_measured_centres_only() {
        let a = track(
            vec![[0.0, 0.0, 0.0], [10.0, 2.0, 1.0], [999.0; 3]],
            vec![1.0, 0.5, 0.0],
            4.0,
        );
        let b = track(vec![[-5.0, 1.0, 0.5]], vec![0.9], 6.0);
        let (min, max, side) = motion_extent(&[a, b]).unwrap();
        assert_eq!((min, max), ([-5.0, 0.0, 0.0], [10.0, 2.0, 1.0]));
        assert_eq!(side, 6.0);
        assert!(motion_extent(&[track(vec![[1.0; 3]], vec![0.0], 1.0)]).is_none());
        assert_eq!(
            track_path(Path::new("/t"), "S9/Walking-1"),
            Path::new("/t/S9__Walking-1.csv")
        );
    }
}
