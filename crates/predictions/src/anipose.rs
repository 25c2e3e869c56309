//! The anipose pose-3d table of a session's predictions: what anipose's own tools
//! (`filter-3d`, `label-3d`, `label-2d-proj`, `label-combined`) and keypoint-MoSeq's
//! `"anipose"` loader read.
//!
//! `<kp>_error` is, in anipose, the mean reprojection error in pixels between the
//! triangulated point and the 2D detections of the views that saw it. bkind3d detects no 2D
//! keypoints: each keypoint is the peak of a 3D heatmap fused from every view, and its 2D
//! keypoint in a view *is* its reprojection, so that error is 0 by construction. It is
//! written as 0 where the keypoint is known and NaN where it is not (anipose's own
//! convention for a point it could not triangulate), so that anipose keeps every known
//! point under its defaults: `filter-3d` drops points whose error exceeds
//! `offset_threshold` (15 px) and treats NaN as 100000; the label commands draw points whose
//! error is below 100 (50 for `label-2d-proj`) and, with `optim = false`, take NaN for
//! 10000. The keypoint's quality is its `score` (the heatmap's peak probability).
//! `<kp>_ncams` is the number of cameras fused (0 where the keypoint is unknown).

use pose::{Pose3d, PoseSequence};

/// The pose-3d table of `poses` with their `confidence` (`[T * J]`), fused from `cameras`
/// views.
///
/// ```
/// let poses = pose::PoseSequence::new(vec!["kp00".into()], vec![0, 1],
///     vec![[1.0, 2.0, 3.0], [f64::NAN; 3]]).unwrap();
/// let table = predictions::anipose::pose3d_table(&poses, &[0.5, f64::NAN], 3);
/// assert_eq!(table.error[0], 0.0);
/// assert!(table.error[1].is_nan());
/// assert_eq!(table.ncams, [3, 0]);
/// ```
pub fn pose3d_table(poses: &PoseSequence, confidence: &[f64], cameras: usize) -> Pose3d {
    let known: Vec<bool> = poses
        .positions
        .iter()
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    Pose3d {
        poses: poses.clone(),
        error: known
            .iter()
            .map(|&k| if k { 0.0 } else { f64::NAN })
            .collect(),
        ncams: known
            .iter()
            .map(|&k| if k { cameras as u32 } else { 0 })
            .collect(),
        score: confidence.to_vec(),
    }
}
