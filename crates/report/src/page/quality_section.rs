//! The report's section of label-free quality figures (the `quality` crate's, as `bkind3d
//! check` prints them): per camera the share of keypoint projections on the subject and of
//! frames without it, per keypoint the jitter while still and moving and the swaps, as
//! tables and bar charts.

use super::html::{Section, Table};
use super::plots::{self, Bars};
use super::{figure, save, ReportPageError};
use quality::summary::{length, percent, KeypointQuality};
use quality::Quality;
use std::path::Path;

/// One of a keypoint's jitter figures.
type Jitter = fn(&KeypointQuality) -> Option<f64>;

fn still(k: &KeypointQuality) -> Option<f64> {
    k.jitter.still
}

fn moving(k: &KeypointQuality) -> Option<f64> {
    k.jitter.moving
}

/// The section for `quality`, its charts drawn into `dir`.
pub fn quality_section(dir: &Path, quality: &Quality) -> Result<Section, ReportPageError> {
    let views = Table {
        header: [
            "camera",
            "frames",
            "projections on the subject",
            "subject out of view",
        ]
        .map(String::from)
        .to_vec(),
        rows: quality
            .views
            .iter()
            .map(|v| {
                vec![
                    v.counts.camera.clone(),
                    v.counts.frames.to_string(),
                    percent(v.inside_share),
                    percent(v.out_of_view_share),
                ]
            })
            .collect(),
    };
    let keypoints = Table {
        header: ["keypoint", "jitter", "still", "moving", "swaps"]
            .map(String::from)
            .to_vec(),
        rows: quality
            .keypoints
            .iter()
            .map(|k| {
                vec![
                    k.name.clone(),
                    length(k.jitter.all),
                    length(k.jitter.still),
                    length(k.jitter.moving),
                    percent(k.swap_share),
                ]
            })
            .collect(),
    };
    let on_subject = Bars {
        categories: quality
            .views
            .iter()
            .map(|v| v.counts.camera.clone())
            .collect(),
        series: vec![(
            "projections on the subject".into(),
            quality
                .views
                .iter()
                .map(|v| 100.0 * v.inside_share.unwrap_or(0.0))
                .collect(),
        )],
        axis: "% of projections, frames where the camera sees the subject".into(),
    };
    let jitter = Bars {
        categories: quality.keypoints.iter().map(|k| k.name.clone()).collect(),
        series: [("still", still as Jitter), ("moving", moving)]
            .into_iter()
            .map(|(name, value)| {
                let values = quality
                    .keypoints
                    .iter()
                    .map(|k| value(k).unwrap_or(0.0))
                    .collect();
                (name.to_string(), values)
            })
            .collect(),
        axis: "median move per frame, world units".into(),
    };
    let s = &quality.summary;
    Ok(Section {
        title: "Quality without labels".into(),
        text: format!(
            "Sessions {}, as bkind3d check measures them (no ground truth read): {} of the \
             keypoint projections fall on the subject's foreground in the frames where a camera \
             sees it ({} sampled frames per session at most); the subject is out of a camera's \
             view in {} of them. A keypoint moves {} world units per frame at the median ({} \
             while the subject is still, {} of the {} steps, and {} while it moves); some pair \
             swaps in {} of the steps.",
            quality.sessions.join(", "),
            percent(s.inside_share),
            quality.thresholds.frames,
            percent(s.out_of_view_share),
            length(s.jitter.all),
            length(s.jitter.still),
            percent(s.still_share),
            s.steps,
            length(s.jitter.moving),
            percent(s.swap_share)
        ),
        tables: vec![views, keypoints],
        figures: vec![
            figure(
                save(dir, "quality-on-subject.png", &plots::bars(&on_subject)?)?,
                "keypoint projections on the subject, per camera",
            ),
            figure(
                save(dir, "quality-jitter.png", &plots::bars(&jitter)?)?,
                "jitter per keypoint, while the subject is still and while it moves",
            ),
        ],
        videos: Vec::new(),
    })
}
