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
pub(super) fn shown_sessions(
    dataset: &Dataset,
    predicted: &[Option<SessionKeypoints>],
) -> Vec<usize> {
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

/// Bytes of the charts and the page, at most: the loss curves, the per-keypoint errors and
/// the edge weights as uncompressed pixels, and the HTML.
const CHARTS_BYTES: u128 = 16 << 20;
/// Bytes of one 3D view of a frame's keypoints (1080x380), uncompressed.
const POSE_VIEW_BYTES: u128 = 1080 * 380 * 3;

/// Bytes of the report of a session whose cameras have `sizes`, with `shown` overlay
/// strips and 3D views as uncompressed PNGs (an upper bound), the charts and, with
/// `video_frames`, that many frames of the strip encoded ([`data::video::encoded_bytes`]).
fn report_bytes(sizes: &[[u32; 2]], shown: usize, video_frames: Option<usize>) -> u128 {
    let strip = crate::page::strip_size(sizes);
    let strip_bytes = 3 * u128::from(strip[0]) * u128::from(strip[1]);
    let video = video_frames.map_or(0, |frames| data::video::encoded_bytes(strip, frames));
    CHARTS_BYTES + shown as u128 * (strip_bytes + POSE_VIEW_BYTES) + video
}

/// What the report writes of the first shown session, estimated before any frame is drawn
/// ([`report_bytes`]).
pub(super) fn disk_need(
    dataset: &Dataset,
    predicted: &[Option<SessionKeypoints>],
    count: usize,
    video: bool,
    out: &Path,
) -> files::DiskNeed {
    let advice = match video {
        true => "leave out --video, or show fewer --frames",
        false => "show fewer --frames",
    };
    let mut need = files::DiskNeed {
        path: out.to_path_buf(),
        bytes: CHARTS_BYTES,
        what: "the report's charts".into(),
        advice: advice.into(),
    };
    let Some(&index) = shown_sessions(dataset, predicted).first() else {
        return need;
    };
    let session = &dataset.sessions[index];
    let sizes: Vec<[u32; 2]> = session.rig.cameras().iter().map(|c| c.size).collect();
    let shown = count.min(session.frame_count);
    let frames = video.then_some(session.frame_count);
    need.bytes = report_bytes(&sizes, shown, frames);
    need.what = format!("the report's charts and {shown} frame(s) over every camera");
    if video {
        let [width, height] = crate::page::strip_size(&sizes);
        need.what += &format!(
            ", and a video of {} frames of {width}x{height}",
            session.frame_count
        );
    }
    need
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_takes_its_charts_its_frames_uncompressed_and_its_video() {
        // Two 128x96 views, each enlarged twice to 256x192, side by side with an 8-pixel gap.
        let sizes = [[128, 96], [128, 96]];
        assert_eq!(crate::page::strip_size(&sizes), [520, 192]);
        let strip = 3 * 520 * 192;
        assert_eq!(
            report_bytes(&sizes, 3, None),
            CHARTS_BYTES + 3 * (strip + 1080 * 380 * 3)
        );
        assert_eq!(
            report_bytes(&sizes, 3, Some(50)) - report_bytes(&sizes, 3, None),
            50 * (100 + 520 * 192 / 10)
        );
    }
}
