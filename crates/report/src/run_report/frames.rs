//! The frames a report shows: test frames of the first shown session over every camera with
//! the discovered keypoints and the true joints projected, their 3D views, and the overlay
//! video of every frame.

use crate::error::ReportError;
use crate::page::overlay::ViewOverlay;
use crate::page::plots::Pose3dView;
use crate::page::{frame_strip, FrameSet, ReportInput};
use data::video::{OddSize, VideoWriter};
use data::Dataset;
use geometry::nalgebra::Point3;
use pose::PoseSequence;
use predictions::SessionKeypoints;
use std::path::{Path, PathBuf};

/// The test sessions (all sessions when there is no split) with predictions, as indices.
fn shown_sessions(dataset: &Dataset, predicted: &[Option<SessionKeypoints>]) -> Vec<usize> {
    (0..dataset.sessions.len())
        .filter(|&i| predicted[i].is_some())
        .filter(|&i| {
            dataset.split.as_ref().is_none_or(|split| {
                split.test.is_empty() || split.is_test(&dataset.sessions[i].name)
            })
        })
        .collect()
}

/// Pixels of `points` in camera `view` of session `index` (`None` behind it or not finite).
fn project(
    dataset: &Dataset,
    index: usize,
    view: usize,
    points: &[[f64; 3]],
) -> Vec<Option<[f64; 2]>> {
    let camera = &dataset.sessions[index].rig.cameras()[view];
    points
        .iter()
        .map(|p| {
            let pixel = camera.project(&Point3::from(*p))?;
            (pixel.x.is_finite() && pixel.y.is_finite()).then_some([pixel.x, pixel.y])
        })
        .collect()
}

/// Keypoints `[K]` and true joints `[J]` (none without `truth`) of frame `t`.
fn pose_at(
    prediction: &SessionKeypoints,
    truth: Option<&PoseSequence>,
    t: usize,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let pose_of = |poses: &PoseSequence| {
        poses
            .row_of_frame(t)
            .map(|row| poses.pose(row).to_vec())
            .unwrap_or_default()
    };
    let keypoints = pose_of(&prediction.poses);
    (keypoints, truth.map(pose_of).unwrap_or_default())
}

/// The ground truth of session `index`, read once for the report's pictures (a session
/// without one, or whose file cannot be read, shows none; the latter with a note).
fn session_truth(dataset: &Dataset, index: usize, notes: &mut Vec<String>) -> Option<PoseSequence> {
    dataset.sessions[index]
        .ground_truth()
        .unwrap_or_else(|error| {
            notes.push(format!("true joints not shown: {error}"));
            None
        })
}

/// Frame `t` of session `index` over every camera.
fn frame_set(
    dataset: &Dataset,
    prediction: &SessionKeypoints,
    truth: Option<&PoseSequence>,
    index: usize,
    t: usize,
) -> Result<FrameSet, ReportError> {
    let session = &dataset.sessions[index];
    let (keypoints, truth) = pose_at(prediction, truth, t);
    let views = (0..session.view_count())
        .map(|view| {
            Ok(ViewOverlay {
                camera: session.rig.cameras()[view].name.clone(),
                frame: session.load_frame(view, t)?,
                keypoints: project(dataset, index, view, &keypoints),
                truth: project(dataset, index, view, &truth),
            })
        })
        .collect::<Result<Vec<_>, data::DataError>>()?;
    Ok(FrameSet {
        caption: format!("session {}, frame {t}", session.name),
        views,
    })
}

/// Overlays and 3D views of `count` frames spread over the first shown session.
pub(super) fn add_frames(
    dataset: &Dataset,
    predicted: &[Option<SessionKeypoints>],
    count: usize,
    input: &mut ReportInput,
) {
    let Some(&index) = shown_sessions(dataset, predicted).first() else {
        return;
    };
    let Some(prediction) = predicted[index].as_ref() else {
        return;
    };
    let truth = session_truth(dataset, index, &mut input.notes);
    let frames = dataset.sessions[index].frame_count;
    let count = count.min(frames);
    for i in 0..count {
        let t = (2 * i + 1) * frames / (2 * count);
        match frame_set(dataset, prediction, truth.as_ref(), index, t) {
            Ok(set) => {
                let (keypoints, truth) = pose_at(prediction, truth.as_ref(), t);
                let caption = set.caption.clone();
                input.frames.push(set);
                input.poses.push((
                    caption,
                    Pose3dView {
                        keypoints,
                        edges: input.edges.clone(),
                        truth,
                    },
                ));
            }
            Err(e) => input.notes.push(format!("frame {t}: {e}")),
        }
    }
}

/// Encodes every frame of the first shown session, streamed through ffmpeg, to a temporary
/// mp4 beside `out` (the page moves it in).
pub(super) fn make_video(
    dataset: &Dataset,
    predicted: &[Option<SessionKeypoints>],
    edges: &[([usize; 2], f64)],
    out: &Path,
    stop: &dyn Fn() -> bool,
) -> Result<Option<PathBuf>, ReportError> {
    let Some(&index) = shown_sessions(dataset, predicted).first() else {
        return Ok(None);
    };
    let Some(prediction) = predicted[index].as_ref() else {
        return Ok(None);
    };
    let path = files::temporary_path(&out.with_extension("overlay.mp4"));
    let session = &dataset.sessions[index];
    // Its notes are add_frames': the same session and file.
    let truth = session_truth(dataset, index, &mut Vec::new());
    let mut writer: Option<VideoWriter> = None;
    for t in 0..session.frame_count {
        if stop() {
            return Err(ReportError::Interrupted);
        }
        let strip = frame_strip(
            &frame_set(dataset, prediction, truth.as_ref(), index, t)?,
            edges,
        );
        let writer = match &mut writer {
            Some(writer) => writer,
            None => writer.insert(VideoWriter::spawn(
                &path,
                [strip.width(), strip.height()],
                dataset.scene.fps,
                OddSize::PadWhite,
            )?),
        };
        writer.push(&strip)?;
    }
    match writer {
        Some(writer) => Ok(Some(writer.finish()?)),
        None => Ok(None),
    }
}
