//! One session checked against what is asked before its first frame is drawn: the session
//! and its predictions exist, the cameras exist, the video is long enough; and the opacity
//! of every keypoint of every frame.

use super::marks::opacity;
use super::{LabelError, LabelOptions, LabelStyle, SKELETON_3D};
use data::{Dataset, Session};
use predictions::SessionKeypoints;

/// One session, checked and ready to draw.
pub(super) struct Plan<'a> {
    pub session: &'a Session,
    pub keypoints: SessionKeypoints,
    /// Rig indices of the cameras to label.
    pub views: Vec<usize>,
    /// `rows[t]`: the keypoints' row of session frame `t`.
    pub rows: Vec<Option<usize>>,
    /// `[T * J]` opacity of every keypoint.
    pub opacities: Vec<f64>,
}

/// The median of the finite values, `None` when there is none.
fn median(mut values: Vec<f64>) -> Option<f64> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some(values[values.len() / 2])
}

/// The opacity of every keypoint of every row.
fn opacities(keypoints: &SessionKeypoints, style: &LabelStyle) -> Vec<f64> {
    let j = keypoints.poses.num_joints();
    let Some(confidence) = &keypoints.confidence else {
        return vec![1.0; keypoints.poses.positions.len()];
    };
    let references: Vec<f64> = (0..j)
        .map(|k| {
            style.confident.unwrap_or_else(|| {
                median(confidence.iter().skip(k).step_by(j).copied().collect()).unwrap_or(f64::NAN)
            })
        })
        .collect();
    confidence
        .iter()
        .enumerate()
        .map(|(i, &c)| opacity(c, references[i % j], style.faded))
        .collect()
}

/// Which of the session's videos is shortest, for the error message: `camera X's video
/// (file, N frames)` when each camera has one video file, else `the session`.
fn shortest_recording(session: &Session) -> String {
    let files = session.source_files();
    if session.is_video() && files.len() == session.view_count() {
        let shortest = files
            .iter()
            .zip(session.rig.cameras())
            .filter_map(|(f, c)| Some((data::video::probe(f).ok()?.frame_count(), c, f)))
            .min_by_key(|(n, _, _)| *n);
        if let Some((n, camera, file)) = shortest {
            return format!(
                "camera {}'s video {} ({n} frames; the session keeps the range all cameras share)",
                camera.name,
                file.display()
            );
        }
    }
    format!("session {:?}", session.name)
}

/// Checks one session and its predictions against what is asked.
pub(super) fn plan<'a>(
    dataset: &'a Dataset,
    name: &str,
    options: &LabelOptions,
) -> Result<Plan<'a>, LabelError> {
    let session = dataset
        .session(name)
        .ok_or_else(|| LabelError::UnknownSession {
            session: name.to_string(),
            dataset: dataset.root.clone(),
            available: dataset.sessions.iter().map(|s| s.name.clone()).collect(),
        })?;
    let keypoints = predictions::read_session(&options.predictions, name)?.ok_or_else(|| {
        LabelError::NoPredictions {
            session: name.to_string(),
            folder: options.predictions.clone(),
        }
    })?;
    let names: Vec<String> = session.rig.names().iter().map(|n| n.to_string()).collect();
    let views = match &options.cameras {
        None => (0..names.len()).collect(),
        Some(wanted) => {
            let mut views = Vec::new();
            for camera in wanted {
                let view =
                    session
                        .rig
                        .index_of(camera)
                        .ok_or_else(|| LabelError::UnknownCamera {
                            camera: camera.clone(),
                            session: name.to_string(),
                            available: names.clone(),
                        })?;
                if !views.contains(&view) {
                    views.push(view);
                }
            }
            views
        }
    };
    if options.skeleton_3d && names.iter().any(|n| n == SKELETON_3D) {
        return Err(LabelError::CameraNamedLike3d {
            session: name.to_string(),
        });
    }
    let poses = &keypoints.poses;
    let cells = poses.positions.len();
    if let Some(confidence) = &keypoints.confidence {
        if confidence.len() != cells {
            return Err(LabelError::ConfidenceCount {
                file: keypoints.source.clone(),
                confidences: confidence.len(),
                positions: cells,
            });
        }
    }
    if let Some(&last) = poses.frames.iter().max() {
        if last >= session.frame_count {
            return Err(LabelError::VideoTooShort {
                session: name.to_string(),
                file: keypoints.source.clone(),
                last,
                frames: session.frame_count,
                what: shortest_recording(session),
            });
        }
    }
    let mut rows = vec![None; session.frame_count];
    for (row, &frame) in poses.frames.iter().enumerate() {
        rows[frame] = Some(row);
    }
    let opacities = opacities(&keypoints, &options.style);
    Ok(Plan {
        session,
        keypoints,
        views,
        rows,
        opacities,
    })
}
