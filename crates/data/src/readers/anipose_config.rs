//! An anipose project's `config.toml`, the keys this reader uses: `nesting`,
//! `video_extension`, `[pipeline] videos_raw` / `calibration_results`, `[triangulation]
//! cam_regex`, `[cameras.<name>] offset = [x, y, width, height]` (videos cropped from the
//! calibrated sensor), and bkind3d's optional `[bkind3d]` scene section (any subset of
//! `units`, `fps`, `cube_centre`, `cube_side`, `frame_gap_s` or `frame_gap_frames`).

use crate::error::DataError;
use geometry::units::LengthUnit;
use regex::Regex;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// anipose's default camera pattern (`[triangulation] cam_regex`).
const DEFAULT_CAM_REGEX: &str = "-cam([A-Z])$";

/// The scene values a project may fix; the rest are derived from the recording.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub(crate) struct SceneOverrides {
    pub units: Option<LengthUnit>,
    pub fps: Option<f64>,
    pub cube_centre: Option<[f64; 3]>,
    pub cube_side: Option<f64>,
    pub frame_gap_frames: Option<usize>,
    pub frame_gap_s: Option<f64>,
}

#[derive(Deserialize)]
struct Pipeline {
    videos_raw: Option<String>,
    calibration_results: Option<String>,
}

#[derive(Deserialize)]
struct Triangulation {
    cam_regex: Option<String>,
}

#[derive(Deserialize)]
struct CameraEntry {
    offset: Option<[i64; 4]>,
}

#[derive(Deserialize)]
struct File {
    video_extension: Option<String>,
    pipeline: Option<Pipeline>,
    triangulation: Option<Triangulation>,
    #[serde(default)]
    cameras: BTreeMap<String, CameraEntry>,
    bkind3d: Option<SceneOverrides>,
}

/// What the reader takes from `config.toml`.
#[derive(Clone, Debug)]
pub(crate) struct AniposeConfig {
    pub path: PathBuf,
    /// Video file extension without the dot, lower case (`None`: any common one).
    pub video_extension: Option<String>,
    /// Folder name of the raw videos (`videos-raw`).
    pub videos_raw: String,
    /// Folder name of the calibration results (`calibration`).
    pub calibration_results: String,
    pub cam_regex: Regex,
    /// Camera name -> crop `[x, y, width, height]` of its videos in the calibrated image.
    pub offsets: BTreeMap<String, [u32; 4]>,
    pub scene: Option<SceneOverrides>,
}

/// Reads `config.toml` at `path`.
pub(crate) fn read(path: &Path) -> Result<AniposeConfig, DataError> {
    let toml_error = |message: String| DataError::Toml {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| DataError::io(path, e))?;
    let file: File = toml::from_str(&text).map_err(|e| DataError::toml_syntax(path, e))?;
    let pattern = file
        .triangulation
        .and_then(|t| t.cam_regex)
        .unwrap_or_else(|| DEFAULT_CAM_REGEX.into());
    let cam_regex = Regex::new(&pattern).map_err(|source| DataError::CamRegex {
        path: path.to_path_buf(),
        pattern: pattern.clone(),
        source,
    })?;
    let mut offsets = BTreeMap::new();
    for (name, entry) in file.cameras {
        if let Some(offset) = entry.offset {
            let valid = offset.iter().all(|&v| v >= 0 && v <= u32::MAX as i64)
                && offset[2] > 0
                && offset[3] > 0;
            if !valid {
                return Err(toml_error(format!(
                    "[cameras.{name}] offset {offset:?}: expected [x, y, width, height] with x, y >= 0 and a positive size"
                )));
            }
            offsets.insert(name, offset.map(|v| v as u32));
        }
    }
    let (videos_raw, calibration_results) = match file.pipeline {
        Some(p) => (p.videos_raw, p.calibration_results),
        None => (None, None),
    };
    Ok(AniposeConfig {
        path: path.to_path_buf(),
        video_extension: file
            .video_extension
            .map(|e| e.trim_start_matches('.').to_ascii_lowercase()),
        videos_raw: videos_raw.unwrap_or_else(|| "videos-raw".into()),
        calibration_results: calibration_results.unwrap_or_else(|| "calibration".into()),
        cam_regex,
        offsets,
        scene: file.bkind3d,
    })
}

impl AniposeConfig {
    /// True for a file name with the project's video extension (any common one when the
    /// config gives none).
    pub fn is_video(&self, path: &Path) -> bool {
        let Some(ext) = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
        else {
            return false;
        };
        match &self.video_extension {
            Some(wanted) => &ext == wanted,
            None => ["mp4", "avi", "mov", "mkv"].contains(&ext.as_str()),
        }
    }

    /// `(trial, camera)` of a video file, as anipose derives them from the file stem: the
    /// camera is the pattern's first group (or whole match), the trial the stem with every
    /// match removed; `None` when the pattern does not match.
    pub fn trial_and_camera(&self, path: &Path) -> Option<(String, String)> {
        let stem = path.file_stem()?.to_string_lossy().into_owned();
        let found = self.cam_regex.captures(&stem)?;
        let camera = found
            .get(1)
            .or_else(|| found.get(0))?
            .as_str()
            .trim()
            .to_string();
        let trial = self.cam_regex.replace_all(&stem, "").trim().to_string();
        Some((trial, camera))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(text: &str) -> Result<AniposeConfig, DataError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("config.toml");
        std::fs::write(&path, text).unwrap();
        read(&path)
    }

    #[test]
    fn camera_and_trial_come_from_the_regex_like_anipose() {
        let c = config("[triangulation]\ncam_regex = '-cam([A-Z])$'\n").unwrap();
        assert_eq!(
            c.trial_and_camera(Path::new("x/vid-2019-cam-camB.mp4")),
            Some(("vid-2019-cam".into(), "B".into()))
        );
        assert_eq!(c.trial_and_camera(Path::new("vid.mp4")), None);
        let synth = config("[triangulation]\ncam_regex = '(cam_[0-9]+)'\n").unwrap();
        assert_eq!(
            synth.trial_and_camera(Path::new("cam_12.mp4")),
            Some(("".into(), "cam_12".into()))
        );
    }

    #[test]
    fn offsets_and_scene_overrides_are_read_and_bad_offsets_named() {
        let c = config(
            "video_extension = '.MP4'\n[cameras.A]\noffset = [10, 20, 640, 480]\n[bkind3d]\ncube_side = 250.0\n",
        )
        .unwrap();
        assert_eq!(c.offsets["A"], [10, 20, 640, 480]);
        assert_eq!(c.scene.as_ref().and_then(|s| s.cube_side), Some(250.0));
        assert!(c.is_video(Path::new("a-camA.mp4")) && !c.is_video(Path::new("a.avi")));
        let bad = config("[cameras.A]\noffset = [10, 20, 0, 480]\n").unwrap_err();
        assert!(bad.to_string().contains("config.toml") && bad.to_string().contains("cameras.A"));
        let regex = config("[triangulation]\ncam_regex = '('\n").unwrap_err();
        assert!(regex.to_string().contains("cam_regex"));
        assert!(std::error::Error::source(&regex).is_some(), "{regex:?}");
        let unit = config("[bkind3d]\nunits = 'furlong'\n").unwrap_err();
        assert!(
            unit.to_string().contains("config.toml")
                && unit.to_string().contains("unknown length unit \"furlong\""),
            "{unit}"
        );
        let metres = config("[bkind3d]\nunits = 'm'\n").unwrap();
        assert_eq!(metres.scene.and_then(|s| s.units), Some(LengthUnit::Metre));
    }
}
