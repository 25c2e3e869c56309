//! The label-free quality figures of a run's predictions for its report: those of `bkind3d
//! check` (the `quality` crate) over the sessions the report shows.

use super::frames::shown_sessions;
use data::Dataset;
use predictions::SessionKeypoints;
use quality::{assess_session, Quality, QualityError, QualityOptions};

/// The figures of the shown sessions (the test sessions with predictions, every session with
/// predictions when there is no split), `frames` sampled per session for the view figures;
/// `None` when no session is shown. `stopped` is asked between sessions.
pub fn label_free_quality(
    dataset: &Dataset,
    predicted: &[Option<SessionKeypoints>],
    frames: usize,
    stopped: &dyn Fn() -> bool,
) -> Result<Option<Quality>, QualityError> {
    let options = QualityOptions {
        frames,
        ..QualityOptions::default()
    };
    let mut figures = Vec::new();
    for index in shown_sessions(dataset, predicted) {
        if stopped() {
            break;
        }
        let Some(keypoints) = &predicted[index] else {
            continue;
        };
        figures.push(assess_session(
            &dataset.sessions[index],
            &keypoints.poses,
            &keypoints.source,
            &options,
            &mut |_, _| {},
        )?);
    }
    if figures.is_empty() {
        return Ok(None);
    }
    Quality::new(&figures, &options).map(Some)
}
