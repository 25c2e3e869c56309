//! The quality figures of sessions added up: per view, per keypoint, per keypoint pair and
//! one summary, printed as tables or serialized as JSON.

use crate::track::{pairs, TrackTally};
use crate::views::ViewTally;
use crate::{median_of, QualityError, QualityOptions, SessionFigures};
use serde::Serialize;
use std::fmt;

/// `part / whole`, `None` when `whole` is 0.
fn share(part: usize, whole: usize) -> Option<f64> {
    (whole > 0).then(|| part as f64 / whole as f64)
}

/// Median distance moved per frame: over still steps, moving steps and both.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Jitter {
    /// Over every step, world units per frame.
    pub all: Option<f64>,
    /// Over the steps where the subject is still.
    pub still: Option<f64>,
    /// Over the steps where the subject moves.
    pub moving: Option<f64>,
}

impl Jitter {
    fn of(still: &[f64], moving: &[f64]) -> Jitter {
        Jitter {
            all: median_of(&[still, moving].concat()),
            still: median_of(still),
            moving: median_of(moving),
        }
    }
}

/// One view's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewQuality {
    /// The counts they are made of.
    #[serde(flatten)]
    pub counts: ViewTally,
    /// Share of keypoint projections inside the subject's foreground, in the frames where
    /// the view sees the subject.
    pub inside_share: Option<f64>,
    /// Share of the sampled frames where the view does not see the subject.
    pub out_of_view_share: Option<f64>,
}

impl ViewQuality {
    fn of(counts: ViewTally) -> ViewQuality {
        ViewQuality {
            inside_share: share(counts.inside, counts.projections),
            out_of_view_share: share(counts.no_foreground + counts.outside_image, counts.frames),
            counts,
        }
    }
}

/// One keypoint's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KeypointQuality {
    /// Its name.
    pub name: String,
    /// Its temporal jitter.
    pub jitter: Jitter,
    /// Share of the checked steps where it swaps with another keypoint.
    pub swap_share: Option<f64>,
}

/// One keypoint pair's swaps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairQuality {
    /// The first keypoint's name.
    pub a: String,
    /// The second keypoint's name.
    pub b: String,
    /// Steps where both are known in both frames.
    pub steps: usize,
    /// Of those, steps where they swap.
    pub swaps: usize,
    /// `swaps / steps`.
    pub swap_share: Option<f64>,
}

/// The figures over everything.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Temporal jitter over every keypoint's steps.
    pub jitter: Jitter,
    /// Share of the steps where the subject is still.
    pub still_share: Option<f64>,
    /// Share of the checked steps where at least one pair swaps.
    pub swap_share: Option<f64>,
    /// Share of keypoint projections inside the subject's foreground, over every view.
    pub inside_share: Option<f64>,
    /// Share of view-frames where the view does not see the subject.
    pub out_of_view_share: Option<f64>,
    /// Steps between consecutive frames with a known keypoint.
    pub steps: usize,
    /// Frames sampled for the view figures, over every session.
    pub sampled_frames: usize,
}

/// The thresholds the figures were measured with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Thresholds {
    /// [`QualityOptions::still_speed`].
    pub still_speed: f64,
    /// [`QualityOptions::swap_ratio`].
    pub swap_ratio: f64,
    /// [`QualityOptions::swap_margin`].
    pub swap_margin: f64,
    /// [`QualityOptions::frames`].
    pub frames: usize,
}

/// The label-free quality figures of one or more sessions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quality {
    /// The sessions they cover.
    pub sessions: Vec<String>,
    /// The figures over everything.
    pub summary: Summary,
    /// Per camera.
    pub views: Vec<ViewQuality>,
    /// Per keypoint.
    pub keypoints: Vec<KeypointQuality>,
    /// Per keypoint pair.
    pub pairs: Vec<PairQuality>,
    /// How they were measured.
    pub thresholds: Thresholds,
}

impl Quality {
    /// Adds up the figures of `sessions` (all of the same keypoints; views are matched by
    /// camera name).
    pub fn new(
        sessions: &[SessionFigures],
        options: &QualityOptions,
    ) -> Result<Quality, QualityError> {
        let names = sessions
            .first()
            .map(|s| s.track.names.clone())
            .unwrap_or_default();
        let mut track = TrackTally::new(&names);
        let mut views: Vec<ViewTally> = Vec::new();
        for figures in sessions {
            if figures.track.names != names {
                return Err(QualityError::Mismatch {
                    source_file: figures.source.clone(),
                    problem: format!(
                        "keypoints {:?} are not those of the other sessions ({names:?})",
                        figures.track.names
                    ),
                });
            }
            track.add(&figures.track);
            for view in &figures.views {
                match views.iter_mut().find(|v| v.camera == view.camera) {
                    Some(mine) => mine.merge(view),
                    None => views.push(view.clone()),
                }
            }
        }
        let views: Vec<ViewQuality> = views.into_iter().map(ViewQuality::of).collect();
        let keypoints = names
            .iter()
            .enumerate()
            .map(|(j, name)| KeypointQuality {
                name: name.clone(),
                jitter: Jitter::of(&track.still[j], &track.moving[j]),
                swap_share: share(track.keypoint_swaps[j], track.checked_steps),
            })
            .collect();
        let pairs = pairs(names.len())
            .into_iter()
            .enumerate()
            .map(|(i, [a, b])| PairQuality {
                a: names[a].clone(),
                b: names[b].clone(),
                steps: track.pair_steps[i],
                swaps: track.pair_swaps[i],
                swap_share: share(track.pair_swaps[i], track.pair_steps[i]),
            })
            .collect();
        let total = |f: fn(&ViewTally) -> usize| views.iter().map(|v| f(&v.counts)).sum::<usize>();
        let [still_steps, moving_steps] = track.step_counts();
        let summary = Summary {
            jitter: Jitter::of(&track.still.concat(), &track.moving.concat()),
            still_share: share(still_steps, still_steps + moving_steps),
            swap_share: share(track.swap_steps, track.checked_steps),
            inside_share: share(total(|v| v.inside), total(|v| v.projections)),
            out_of_view_share: share(
                total(|v| v.no_foreground + v.outside_image),
                total(|v| v.frames),
            ),
            steps: still_steps + moving_steps,
            sampled_frames: views.iter().map(|v| v.counts.frames).max().unwrap_or(0),
        };
        Ok(Quality {
            sessions: sessions.iter().map(|s| s.session.clone()).collect(),
            summary,
            views,
            keypoints,
            pairs,
            thresholds: Thresholds {
                still_speed: options.still_speed,
                swap_ratio: options.swap_ratio,
                swap_margin: options.swap_margin,
                frames: options.frames,
            },
        })
    }
}

/// A share as a percentage, `-` when unknown.
pub fn percent(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{:.1} %", 100.0 * v))
}

/// A length, `-` when unknown.
pub fn length(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.2}"))
}

/// Pairs printed in the table: those that swap most, at most this many.
const PRINTED_PAIRS: usize = 5;

impl fmt::Display for Quality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "sessions: {}", self.sessions.join(", "))?;
        writeln!(f)?;
        writeln!(
            f,
            "{:<16} {:>8} {:>12} {:>12}",
            "view", "frames", "inside fg", "out of view"
        )?;
        for view in &self.views {
            writeln!(
                f,
                "{:<16} {:>8} {:>12} {:>12}",
                view.counts.camera,
                view.counts.frames,
                percent(view.inside_share),
                percent(view.out_of_view_share)
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "{:<16} {:>10} {:>10} {:>10} {:>8}",
            "keypoint", "jitter", "still", "moving", "swaps"
        )?;
        for k in &self.keypoints {
            writeln!(
                f,
                "{:<16} {:>10} {:>10} {:>10} {:>8}",
                k.name,
                length(k.jitter.all),
                length(k.jitter.still),
                length(k.jitter.moving),
                percent(k.swap_share)
            )?;
        }
        let mut swapping: Vec<&PairQuality> = self.pairs.iter().filter(|p| p.swaps > 0).collect();
        swapping.sort_by_key(|p| std::cmp::Reverse(p.swaps));
        if !swapping.is_empty() {
            writeln!(f)?;
            writeln!(f, "pairs that swap most:")?;
            for pair in swapping.iter().take(PRINTED_PAIRS) {
                writeln!(
                    f,
                    "  {} <-> {}: {} of {} steps ({})",
                    pair.a,
                    pair.b,
                    pair.swaps,
                    pair.steps,
                    percent(pair.swap_share)
                )?;
            }
        }
        let s = &self.summary;
        writeln!(f)?;
        writeln!(
            f,
            "summary: jitter {} per frame (still {}, moving {}; still {} of {} steps), swaps in {} \
             of steps, {} of projections inside the foreground, out of view in {} of {} sampled \
             frames",
            length(s.jitter.all),
            length(s.jitter.still),
            length(s.jitter.moving),
            percent(s.still_share),
            s.steps,
            percent(s.swap_share),
            percent(s.inside_share),
            percent(s.out_of_view_share),
            s.sampled_frames
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figures(name: &str, names: &[&str], camera: &str, inside: usize) -> SessionFigures {
        let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        let mut track = TrackTally::new(&names);
        track.still[0] = vec![1.0, 3.0];
        track.moving[0] = vec![10.0];
        track.checked_steps = 3;
        track.swap_steps = 1;
        SessionFigures {
            session: name.into(),
            source: format!("{name}.npz").into(),
            track,
            views: vec![ViewTally {
                camera: camera.into(),
                frames: 4,
                no_foreground: 1,
                outside_image: 0,
                projections: 6,
                inside,
            }],
        }
    }

    #[test]
    fn sessions_add_up_by_keypoint_and_camera() {
        let sessions = [
            figures("a", &["nose", "tail"], "cam_1", 6),
            figures("b", &["nose", "tail"], "cam_1", 0),
            figures("c", &["nose", "tail"], "cam_2", 3),
        ];
        let quality = Quality::new(&sessions, &QualityOptions::default()).unwrap();
        assert_eq!(quality.views.len(), 2);
        assert_eq!(quality.views[0].inside_share, Some(0.5));
        assert_eq!(quality.views[0].out_of_view_share, Some(0.25));
        assert_eq!(quality.summary.inside_share, Some(0.5));
        assert_eq!(quality.summary.swap_share, Some(3.0 / 9.0));
        assert_eq!(quality.keypoints[0].jitter.still, Some(2.0));
        assert_eq!(quality.keypoints[0].jitter.moving, Some(10.0));
        assert_eq!(quality.keypoints[0].jitter.all, Some(3.0));
        assert_eq!(quality.keypoints[1].jitter.all, None);
        assert_eq!(quality.pairs.len(), 1);
        let table = quality.to_string();
        assert!(table.contains("cam_2"), "{table}");
        assert!(table.contains("summary: jitter 3.00"), "{table}");
    }

    #[test]
    fn sessions_of_other_keypoints_are_refused() {
        let sessions = [
            figures("a", &["nose", "tail"], "cam_1", 6),
            figures("b", &["nose", "ear"], "cam_1", 6),
        ];
        let error = Quality::new(&sessions, &QualityOptions::default()).unwrap_err();
        assert!(error.to_string().starts_with("b.npz: keypoints"), "{error}");
    }
}
