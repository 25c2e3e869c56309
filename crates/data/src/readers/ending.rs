//! The end every layout reader shares, [`finish`]: from the sessions read to the checked
//! [`Dataset`] (the split read or derived and checked against the sessions, the dataset's
//! rig, the scene stated or derived, and the check that each calibration's unit of length
//! fits the scene's).

use crate::dataset::{Dataset, Scene, Session};
use crate::error::DataError;
use crate::frame_source::FrameSource;
use crate::options::{Layout, OpenOptions};
use crate::project::{self, SceneSection, Split};
use crate::readers::anipose_config::SceneOverrides;
use crate::readers::scene_estimate::{self, MotionBox, SceneInputs};
use geometry::units::{check_scene_units, LengthUnit};
use geometry::Rig;
use std::path::{Path, PathBuf};

/// Where the split comes from.
pub(crate) enum SplitFrom<'a> {
    /// `split.toml` in the dataset root, when there is one.
    File,
    /// The sessions whose subject (`subject_of(name)`) is one of `test_subjects` are the
    /// test split, the others the train split.
    Subjects {
        /// The test subjects.
        test_subjects: &'a [String],
        /// A session name's subject.
        subject_of: fn(&str) -> Option<&str>,
    },
}

/// Where the scene comes from.
pub(crate) enum SceneFrom<'a> {
    /// The project's `[bkind3d]` section states every value.
    Section(SceneSection),
    /// Derived from the recording (`scene_estimate`).
    Derived {
        /// What the project's `[bkind3d]` section fixes, if it has one.
        overrides: Option<&'a SceneOverrides>,
        /// The layout's unit of length, if it has one.
        units: Option<LengthUnit>,
        /// The layout's frame rate; `None`: the first session's videos' (0 for images).
        fps: Option<f64>,
        /// The layout's cube side (the paper's room cube: 1000 mm Rat7M, 7500 mm Human3.6M).
        cube_side: Option<f64>,
        /// The layout's frame gap in seconds (the paper's: 0.66 s Rat7M, 0.4 s Human3.6M).
        frame_gap_s: Option<f64>,
    },
}

/// What a layout reader read, for [`finish`].
pub(crate) struct Read<'a> {
    /// The dataset folder.
    pub root: &'a Path,
    /// The layout it was read as.
    pub layout: Layout,
    /// The options it was opened with.
    pub options: &'a OpenOptions,
    /// The sessions read (possibly none, when every one was left out).
    pub sessions: Vec<Session>,
    /// The warnings so far (the reasons sessions were left out, ...).
    pub warnings: Vec<String>,
    /// Where the split comes from.
    pub split: SplitFrom<'a>,
    /// Where the scene comes from.
    pub scene: SceneFrom<'a>,
}

/// The dataset of what a reader read: an error when no session was read; the split read or
/// derived, and checked; the dataset's rig; the scene; and each calibration checked against
/// the scene's unit (a calibration in metres against a scene in millimetres is an error
/// naming the calibration file and both units).
pub(crate) fn finish(read: Read) -> Result<Dataset, DataError> {
    let Read {
        root,
        layout,
        options,
        sessions,
        mut warnings,
        split,
        scene,
    } = read;
    if sessions.is_empty() {
        return Err(no_sessions(root, &warnings));
    }
    let split = match split {
        SplitFrom::File => {
            let mut split = project::read_split(root)?;
            check_split(root, &mut split, &sessions, options, &mut warnings)?;
            split
        }
        SplitFrom::Subjects {
            test_subjects,
            subject_of,
        } => Some(split_by_subject(&sessions, test_subjects, subject_of)),
    };
    let rig = dataset_rig(&sessions, &mut warnings);
    let mut sessions = sessions;
    load_tracks(root, options, &mut sessions, &mut warnings)?;
    let motion = motion_box(&sessions);
    let (scene, unit_origin) = match scene {
        SceneFrom::Section(section) => {
            let stated = Scene {
                units: Some(section.units),
                fps: section.fps,
                cube_centre: section.cube_centre,
                cube_side: section.cube_side,
                frame_gap_s: section.frame_gap_frames as f64 / section.fps.max(f64::MIN_POSITIVE),
                subject_side: None,
            };
            let overrides = SceneOverrides {
                cube_centre: Some(stated.cube_centre),
                cube_side: Some(stated.cube_side),
                fps: Some(stated.fps),
                frame_gap_s: Some(stated.frame_gap_s),
                ..SceneOverrides::default()
            };
            let scene = scene_estimate::derive(&SceneInputs {
                overrides: Some(&overrides),
                cube_centre: options.cube_centre,
                cube_side: options.cube_side,
                motion,
                rig: &rig,
                fps: stated.fps,
                units: stated.units,
                frame_gap_s: None,
                subject_side: options.subject_side,
            });
            (scene, config_units(root))
        }
        SceneFrom::Derived {
            overrides,
            units,
            fps,
            cube_side,
            frame_gap_s,
        } => {
            let origin = match overrides.and_then(|o| o.units) {
                Some(_) => config_units(root),
                None => format!("the {layout} layout"),
            };
            // The project's values, then the layout's room cube side.
            let project = overrides.cloned().unwrap_or_default();
            let fixed = SceneOverrides {
                cube_side: project.cube_side.or(cube_side),
                ..project
            };
            let scene = scene_estimate::derive(&SceneInputs {
                overrides: Some(&fixed),
                cube_centre: options.cube_centre,
                cube_side: options.cube_side,
                motion,
                rig: &rig,
                fps: fps.unwrap_or_else(|| video_fps(&sessions[0])),
                units,
                frame_gap_s,
                subject_side: options.subject_side,
            });
            (scene, origin)
        }
    };
    check_scene(root, &scene)?;
    check_units(&sessions, &scene, &unit_origin)?;
    Ok(Dataset {
        root: root.to_path_buf(),
        layout,
        rig,
        sessions,
        split,
        scene,
        warnings,
    })
}

/// Gives each session its localiser track (in `options.tracks`, else `bkind3d-locate/` in
/// the dataset folder, when that exists); a session without one gets a warning. A track that
/// does not fit its session (another frame count) is an error naming it.
fn load_tracks(
    root: &Path,
    options: &OpenOptions,
    sessions: &mut [Session],
    warnings: &mut Vec<String>,
) -> Result<(), DataError> {
    let dir = options
        .tracks
        .clone()
        .unwrap_or_else(|| root.join(project::TRACKS));
    if !dir.is_dir() {
        if options.tracks.is_some() {
            return Err(DataError::layout(&dir, "is not a folder of subject tracks"));
        }
        return Ok(());
    }
    for session in sessions {
        let path = crate::track::track_path(&dir, &session.name);
        if !path.is_file() {
            warnings.push(format!(
                "{}: no subject track of session {}; run `bkind3d locate`",
                dir.display(),
                session.name
            ));
            continue;
        }
        let track = crate::track::SubjectTrack::read_csv(&path)?;
        crate::track::check_track(&track, &session.rig)
            .map_err(|problem| DataError::layout(&path, problem))?;
        if track.len() != session.frame_count {
            return Err(DataError::layout(
                &path,
                format!(
                    "tracks {} frames, session {} has {}: run `bkind3d locate` again",
                    track.len(),
                    session.name,
                    session.frame_count
                ),
            ));
        }
        session.track = Some(track);
    }
    Ok(())
}

/// The box the subject's centre moved in over the sessions' tracks, when there are tracks.
fn motion_box(sessions: &[Session]) -> Option<MotionBox> {
    let tracks: Vec<crate::track::SubjectTrack> =
        sessions.iter().filter_map(|s| s.track.clone()).collect();
    crate::track::motion_extent(&tracks).map(|(min, max, body_side)| MotionBox {
        min,
        max,
        body_side,
    })
}

/// Rejects a cube option or section that is not a finite cube.
fn check_scene(root: &Path, scene: &Scene) -> Result<(), DataError> {
    if !(scene.cube_side.is_finite() && scene.cube_side > 0.0)
        || scene.cube_centre.iter().any(|c| !c.is_finite())
    {
        return Err(DataError::layout(
            root,
            format!(
                "the reconstruction cube (centre {:?}, side {}) must have a finite centre and a \
                 positive side (--cube-centre X,Y,Z, --cube-side SIDE or the project's [bkind3d])",
                scene.cube_centre, scene.cube_side
            ),
        ));
    }
    if !(scene.frame_gap_s.is_finite() && scene.frame_gap_s > 0.0) {
        return Err(DataError::layout(
            root,
            format!(
                "the frame gap must be a positive number of seconds, not {}",
                scene.frame_gap_s
            ),
        ));
    }
    Ok(())
}

/// Where a scene unit stated by the project comes from.
fn config_units(root: &Path) -> String {
    format!(
        "`units` in {} [bkind3d]",
        root.join(project::CONFIG).display()
    )
}

/// The frame rate of the session's first video (0 for image folders).
fn video_fps(session: &Session) -> f64 {
    match &session.source {
        FrameSource::Video(video) => video.views[0].stream.fps(),
        FrameSource::ImageFolders { .. } => 0.0,
    }
}

/// Checks every session's calibration (each file once) against the scene's unit, with the
/// cube side as the scene's extent; nothing to check when the scene states no unit.
fn check_units(sessions: &[Session], scene: &Scene, origin: &str) -> Result<(), DataError> {
    let Some(unit) = scene.units else {
        return Ok(());
    };
    let mut checked: Vec<&PathBuf> = Vec::new();
    for session in sessions {
        if checked.contains(&&session.calibration) {
            continue;
        }
        check_scene_units(&session.rig, scene.cube_side, unit).map_err(|source| {
            DataError::Units {
                calibration: session.calibration.clone(),
                scene: format!("{unit} by {origin}, cube side {}", scene.cube_side),
                source,
            }
        })?;
        checked.push(&session.calibration);
    }
    Ok(())
}

/// Checks that `split` names only existing sessions; with `skip_bad_sessions`, sessions left
/// out are dropped from the split with a warning instead.
fn check_split(
    root: &Path,
    split: &mut Option<Split>,
    sessions: &[Session],
    options: &OpenOptions,
    warnings: &mut Vec<String>,
) -> Result<(), DataError> {
    let Some(split) = split else {
        return Ok(());
    };
    let path = root.join(project::SPLIT);
    for list in [&mut split.train, &mut split.test] {
        let mut kept = Vec::with_capacity(list.len());
        for name in list.drain(..) {
            if sessions.iter().any(|s| s.name == name) {
                kept.push(name);
            } else if options.skip_bad_sessions {
                warnings.push(format!(
                    "{}: session {name} left out of the split",
                    path.display()
                ));
            } else {
                return Err(DataError::layout(
                    &path,
                    format!("names session {name}, which has no frames"),
                ));
            }
        }
        *list = kept;
    }
    Ok(())
}

/// The rig of the first session, which [`Dataset::rig`] exposes; a warning when sessions
/// were calibrated differently.
fn dataset_rig(sessions: &[Session], warnings: &mut Vec<String>) -> Rig {
    let first = sessions[0].rig.clone();
    if sessions.iter().any(|s| s.rig != first) {
        warnings.push(format!(
            "sessions have different calibrations; Dataset::rig is session {}'s, use Session::rig",
            sessions[0].name
        ));
    }
    first
}

/// The error of a dataset whose every session was left out.
pub(crate) fn no_sessions(root: &Path, problems: &[String]) -> DataError {
    DataError::layout(
        root,
        format!("no session could be read: {}", problems.join("; ")),
    )
}

/// The split of the sessions by subject: test when `subject_of(name)` is one of
/// `test_subjects`, train otherwise (both in session order).
fn split_by_subject(
    sessions: &[Session],
    test_subjects: &[String],
    subject_of: fn(&str) -> Option<&str>,
) -> Split {
    let (test, train) = sessions
        .iter()
        .map(|s| s.name.clone())
        .partition(|n| subject_of(n).is_some_and(|s| test_subjects.iter().any(|t| t == s)));
    Split {
        train,
        validation: Vec::new(),
        test,
    }
}
