//! The synthetic benchmark's layout (what `bkind3d synth` writes): root calibration,
//! `config.toml` with `[bkind3d]`, `frames/<session>/<camera>/*.png`, ground truth and split.
//! Without `frames/` the same project is read from its `videos-raw/` like any anipose one.

use crate::dataset::{Dataset, Session};
use crate::error::DataError;
use crate::frame_source::FrameSource;
use crate::options::OpenOptions;
use crate::project;
use crate::readers::ending::{finish, Read, SceneFrom, SplitFrom};
use crate::readers::{anipose, fit_rig, sorted_entries, Layout};
use crate::truth::GroundTruth;
use geometry::Rig;
use std::path::{Path, PathBuf};

/// Opens the synthetic dataset at `root` (from its `videos-raw/` as an anipose project when
/// there is no `frames/`).
pub(crate) fn open(root: &Path, options: &OpenOptions) -> Result<Dataset, DataError> {
    let frames_root = root.join(project::FRAMES);
    if !frames_root.is_dir() {
        if root.join(project::VIDEOS).is_dir() {
            return anipose::open(root, options, Layout::Synthetic);
        }
        return Err(DataError::layout(
            &frames_root,
            "missing, and there is no videos-raw/ either: frames/<session>/<camera>/*.png or videos-raw/<session>/<camera>.mp4",
        ));
    }
    let section = project::read_scene_section(root)?;
    let calibration = root.join(project::CALIBRATION);
    if !calibration.is_file() {
        return Err(DataError::layout(
            &calibration,
            format!(
                "missing: the frames in {} need the calibration of their cameras here",
                frames_root.display()
            ),
        ));
    }
    let rig = geometry::calib::anipose::read(&calibration)
        .map_err(|e| DataError::calibration(&calibration, e))?;
    if rig.len() < 2 {
        return Err(DataError::calibration_content(
            &calibration,
            format!("needs at least 2 cameras, has {}", rig.len()),
        ));
    }
    let mut files = Vec::new();
    for name in sorted_entries(&frames_root, |p| p.is_dir())? {
        files.push((name.clone(), session_files(root, &name, &rig)?));
    }
    if files.is_empty() {
        return Err(DataError::layout(&frames_root, "has no session folders"));
    }
    let size = common_image_size(&files)?;
    let rig = fit_rig(&rig, &vec![size; rig.len()], options.size, &calibration)?;
    let mut sessions = Vec::with_capacity(files.len());
    for (name, views) in files {
        let frame_count = views[0].len();
        let truth_path = project::ground_truth_path(root, &name);
        sessions.push(Session {
            truth: GroundTruth::csv_if_present(&truth_path, frame_count, frame_count),
            name,
            frame_count,
            rig: rig.clone(),
            calibration: calibration.clone(),
            track: None,
            source: FrameSource::ImageFolders {
                files: views,
                numbers: None,
                selected: None,
                size: options.size,
            },
        });
    }
    finish(Read {
        root,
        layout: Layout::Synthetic,
        options,
        sessions,
        warnings: Vec::new(),
        split: SplitFrom::File,
        scene: SceneFrom::Section(section),
    })
}

/// `files[view][t]` of session `name`: every camera's PNG frames, the same count each.
fn session_files(root: &Path, name: &str, rig: &Rig) -> Result<Vec<Vec<PathBuf>>, DataError> {
    let mut files: Vec<Vec<PathBuf>> = Vec::with_capacity(rig.len());
    for camera in rig.names() {
        let dir = project::frame_dir(root, name, camera);
        if !dir.is_dir() {
            return Err(DataError::layout(
                &dir,
                format!("session {name} has no frames for camera {camera}"),
            ));
        }
        let is_png =
            |p: &Path| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let view: Vec<PathBuf> = sorted_entries(&dir, is_png)?
            .into_iter()
            .map(|f| dir.join(f))
            .collect();
        if view.is_empty() {
            return Err(DataError::layout(
                &dir,
                format!("session {name}, camera {camera}: no PNG frames"),
            ));
        }
        if let Some(first) = files.first().map(Vec::len) {
            if view.len() != first {
                return Err(DataError::layout(
                    &dir,
                    format!(
                        "session {name}: camera {camera} has {} frames, camera {} has {first}",
                        view.len(),
                        rig.names()[0]
                    ),
                ));
            }
        }
        files.push(view);
    }
    Ok(files)
}

/// The one size of all frames (first and last frame of every view are checked).
fn common_image_size(sessions: &[(String, Vec<Vec<PathBuf>>)]) -> Result<[u32; 2], DataError> {
    let mut size: Option<([u32; 2], &PathBuf)> = None;
    for view in sessions.iter().flat_map(|(_, views)| views) {
        for path in [&view[0], &view[view.len() - 1]] {
            let (w, h) = image::image_dimensions(path).map_err(|e| DataError::image(path, e))?;
            match size {
                None => size = Some(([w, h], path)),
                Some((s, first)) if s != [w, h] => {
                    return Err(DataError::layout(
                        path,
                        format!("is {w}x{h}, but {} is {}x{}", first.display(), s[0], s[1]),
                    ));
                }
                _ => {}
            }
        }
    }
    size.map(|(s, _)| s)
        .ok_or_else(|| DataError::Config("no frames to size the cameras by".into()))
}
