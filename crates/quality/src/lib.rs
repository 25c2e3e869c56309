//! Label-free quality figures of predicted 3D keypoints, the figures a user without labels
//! can trust: from a session's keypoints (a [`pose::PoseSequence`], NaN for missing), its
//! rig and its frames, and nothing else (no ground truth).
//!
//! - **Temporal jitter** ([`track`]), per keypoint and overall: the median distance a
//!   keypoint moves from one frame to the next (world units per frame), over the steps where
//!   the subject is still and where it moves. A step is still when the keypoints' mean moves
//!   less than [`QualityOptions::still_speed`] times the keypoints' spread (the median over
//!   frames of their root-mean-square distance to their mean) per frame ([`motion`]): while
//!   still, what a keypoint moves is mostly noise.
//! - **Swaps** ([`track`]), per keypoint pair: the share of steps where two keypoints trade
//!   places, the crossed matching of frame `t + 1` to frame `t` costing less than
//!   [`QualityOptions::swap_ratio`] times the straight one and saving at least
//!   [`QualityOptions::swap_margin`] times the spread.
//! - **Views** ([`views`]): over at most [`QualityOptions::frames`] frames spread evenly
//!   over the session, per view the share of keypoint projections inside the subject's
//!   foreground (`locate`'s backgrounds and foreground masks, their largest region) in the
//!   frames where the view sees the subject, and the share of frames where it does not (no
//!   foreground, or the keypoints' mean projects outside the image).
//!
//! The figures of sessions add up ([`SessionFigures`]) into one [`Quality`], a table or JSON.
//!
//! ```
//! use pose::PoseSequence;
//! use quality::{track::TrackTally, QualityOptions};
//! // One keypoint pair 100 apart, at rest, each shaking by 1 across: jitter 2 per frame.
//! let positions = (0..11)
//!     .flat_map(|t| {
//!         let y = if t % 2 == 0 { 1.0 } else { -1.0 };
//!         [[0.0, y, 0.0], [100.0, -y, 0.0]]
//!     })
//!     .collect();
//! let poses = PoseSequence::new(PoseSequence::keypoint_names(2), (0..11).collect(), positions)
//!     .unwrap();
//! let tally = TrackTally::of(&poses, &QualityOptions::default());
//! assert_eq!(tally.step_counts(), [10, 0]);
//! assert_eq!(quality::median_of(&tally.still[0]), Some(2.0));
//! ```

#![warn(missing_docs)]

mod error;
pub mod motion;
pub mod summary;
pub mod track;
pub mod views;

pub use error::QualityError;
pub use summary::Quality;

use data::dataset::Session;
use pose::PoseSequence;
use std::path::{Path, PathBuf};
use track::TrackTally;
use views::ViewTally;

/// How the figures are measured.
#[derive(Clone, Debug, PartialEq)]
pub struct QualityOptions {
    /// A step is still when the keypoints' mean moves less than this many times the
    /// keypoints' spread per frame.
    pub still_speed: f64,
    /// A pair swaps when the crossed matching costs less than this share of the straight one.
    pub swap_ratio: f64,
    /// ... and saves at least this many times the keypoints' spread.
    pub swap_margin: f64,
    /// Frames sampled per session for the view figures, at most.
    pub frames: usize,
    /// How the subject's foreground is found (the localiser's own defaults).
    pub locate: locate::LocateOptions,
}

/// The frames sampled per session by default for the view figures.
pub const DEFAULT_FRAMES: usize = 300;

impl Default for QualityOptions {
    fn default() -> Self {
        QualityOptions {
            still_speed: 0.02,
            swap_ratio: 0.5,
            swap_margin: 0.1,
            frames: DEFAULT_FRAMES,
            locate: locate::LocateOptions::default(),
        }
    }
}

/// The median of the finite `values` (`None` when there are none).
pub fn median_of(values: &[f64]) -> Option<f64> {
    locate::size::median(&mut values.to_vec())
}

/// The figures of one session, ready to add up with others.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionFigures {
    /// The session's name.
    pub session: String,
    /// The predictions file its keypoints came from.
    pub source: PathBuf,
    /// Jitter and swaps.
    pub track: TrackTally,
    /// Per view (rig order), the foreground and out-of-view counts.
    pub views: Vec<ViewTally>,
}

/// The figures of `session` for the keypoints `poses` (read from `source`);
/// `progress(done, total)` is called as the sampled frames are read.
pub fn assess_session(
    session: &Session,
    poses: &PoseSequence,
    source: &Path,
    options: &QualityOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SessionFigures, QualityError> {
    Ok(SessionFigures {
        session: session.name.clone(),
        source: source.to_path_buf(),
        track: TrackTally::of(poses, options),
        views: views::view_tallies(session, poses, source, options, progress)?,
    })
}
