//! The on-disk layouts a dataset is read from, their detection, and what they share
//! (listing folders, fitting cameras to the frame size, checking ground truth; the shared
//! ending, from the sessions read to the [`Dataset`], is `ending`).

mod anipose;
mod anipose_config;
mod ending;
#[cfg(feature = "h36m")]
mod h36m;
mod rat7m;
mod scene_estimate;
mod synthetic;

use crate::dataset::{Dataset, Session};
use crate::error::DataError;
use crate::options::{Layout, OpenOptions};
use crate::project;
use geometry::rig::{natural_cmp, DuplicateCamera};
use geometry::Rig;
use std::path::Path;

impl Dataset {
    /// Opens and validates the dataset at `root`, detecting its layout.
    pub fn open(root: &Path) -> Result<Dataset, DataError> {
        Dataset::open_with(root, &OpenOptions::default())
    }

    /// Opens and validates the dataset at `root` as `options` say (its layout detected first
    /// when `Auto`).
    pub fn open_with(root: &Path, options: &OpenOptions) -> Result<Dataset, DataError> {
        if !root.exists() {
            return Err(DataError::layout(
                root,
                "does not exist (give the dataset folder: the one holding config.toml, a mocap-*.mat or S*/ subjects)",
            ));
        }
        if !root.is_dir() {
            return Err(DataError::layout(
                root,
                "is a file, not a dataset folder (give the folder that holds it)",
            ));
        }
        let layout = match options.layout {
            Layout::Auto => detect(root)?,
            chosen => chosen,
        };
        let mut dataset = match layout {
            Layout::Synthetic => synthetic::open(root, options),
            Layout::Anipose => anipose::open(root, options, Layout::Anipose),
            Layout::Rat7m => rat7m::open(root, options),
            #[cfg(feature = "h36m")]
            Layout::H36m => h36m::open(root, options),
            #[cfg(not(feature = "h36m"))]
            Layout::H36m => Err(DataError::layout(
                root,
                "the h36m layout needs bkind3d built with the `h36m` feature (HDF5)",
            )),
            Layout::Auto => Err(DataError::layout(root, "layout detection returned auto")),
        }?;
        if let Some(cameras) = &options.cameras {
            dataset.keep_cameras(cameras)?;
        }
        Ok(dataset)
    }
}

/// The layout of `root`, when its contents say so unambiguously.
pub fn detect(root: &Path) -> Result<Layout, DataError> {
    let config = root.join(project::CONFIG);
    let has_mocap = sorted_entries(root, |p| p.is_file() && rat7m::session_of_mat(p).is_some())?
        .into_iter()
        .next()
        .is_some();
    if config.is_file() {
        if has_mocap {
            return Err(DataError::layout(
                root,
                "holds both config.toml (anipose) and mocap-*.mat (Rat7M) files: choose with --layout",
            ));
        }
        // A project whose `[bkind3d]` table states the whole scene (what `synth` writes) is
        // synthetic; an anipose project may fix a few scene values there and stays anipose.
        anipose_config::read(&config)?;
        let synthetic = project::read_scene_section(root).is_ok()
            && root.join(project::CALIBRATION).is_file()
            && (root.join(project::FRAMES).is_dir() || root.join(project::VIDEOS).is_dir());
        return Ok(if synthetic {
            Layout::Synthetic
        } else {
            Layout::Anipose
        });
    }
    if has_mocap {
        return Ok(Layout::Rat7m);
    }
    let h36m = sorted_entries(root, |p| p.is_dir())?.iter().any(|s| {
        s.starts_with('S')
            && sorted_entries(&root.join(s), |p| p.join("annot.h5").is_file())
                .is_ok_and(|sessions| !sessions.is_empty())
    });
    if h36m {
        return Ok(Layout::H36m);
    }
    Err(DataError::layout(
        root,
        "layout not recognized: expected config.toml (anipose / synthetic), mocap-sX-dY.mat (rat7m) or S*/<action>/annot.h5 (h36m)",
    ))
}

/// Names of the entries of `dir` that satisfy `keep`, in natural order.
pub(crate) fn sorted_entries(
    dir: &Path,
    keep: impl Fn(&Path) -> bool,
) -> Result<Vec<String>, DataError> {
    let entries = std::fs::read_dir(dir).map_err(|e| DataError::io(dir, e))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| DataError::io(dir, e))?;
        if keep(&entry.path()) {
            names.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    names.sort_by(|a, b| natural_cmp(a, b));
    Ok(names)
}

/// `rig` sized like the frames: camera `i` delivers `frame_sizes[i]` (calibrations made at
/// another resolution of the same aspect are rescaled), then everything is resized to
/// `target` when given. `calibration` names the file in errors.
pub(crate) fn fit_rig(
    rig: &Rig,
    frame_sizes: &[[u32; 2]],
    target: Option<[u32; 2]>,
    calibration: &Path,
) -> Result<Rig, DataError> {
    let mut cameras = Vec::with_capacity(rig.len());
    for (camera, &[w, h]) in rig.cameras().iter().zip(frame_sizes) {
        let [cw, ch] = camera.size;
        let aspect = w as f64 / h as f64;
        if (cw as f64 / ch as f64 - aspect).abs() > 0.01 * aspect {
            return Err(DataError::calibration_content(
                calibration,
                format!(
                    "camera {} is calibrated at {cw}x{ch}, its frames are {w}x{h} (another aspect ratio)",
                    camera.name
                ),
            ));
        }
        let fitted = if [cw, ch] == [w, h] {
            camera.clone()
        } else {
            camera.resized(w, h)
        };
        cameras.push(match target {
            Some([tw, th]) if [tw, th] != [w, h] => fitted.resized(tw, th),
            _ => fitted,
        });
    }
    Rig::new(cameras).map_err(|DuplicateCamera(name)| {
        DataError::calibration_content(calibration, format!("duplicate camera {name}"))
    })
}

/// Adds a session read to `sessions`; a failure is returned, or recorded in `warnings` when
/// the options skip bad sessions.
pub(crate) fn keep_session(
    session: Result<Session, DataError>,
    name: &str,
    options: &OpenOptions,
    sessions: &mut Vec<Session>,
    warnings: &mut Vec<String>,
) -> Result<(), DataError> {
    match session {
        Ok(session) => sessions.push(session),
        Err(error) if options.skip_bad_sessions => {
            warnings.push(format!("session {name} left out: {error}"))
        }
        Err(error) => return Err(error),
    }
    Ok(())
}
