//! The on-disk project of a dataset (Anipose-like): folder and file names, and the small TOML
//! files written next to the frames (`config.toml` with its `[bkind3d]` scene, `split.toml`).

use crate::error::DataError;
use geometry::units::LengthUnit;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The calibration of every camera (anipose format), relative to the dataset root.
pub const CALIBRATION: &str = "calibration/calibration.toml";
/// The project settings (anipose keys and bkind3d's `[bkind3d]` scene section).
pub const CONFIG: &str = "config.toml";
/// The train / test split and each session's subject.
pub const SPLIT: &str = "split.toml";
/// The true skeleton of a synthetic dataset (for reference; training never reads it).
pub const SKELETON: &str = "skeleton.toml";
/// What a synthetic dataset holds, for people.
pub const README: &str = "README.md";
/// All views of a few frames of the first session, the last row with the true joints.
pub const CONTACT_SHEET: &str = "contact-sheet.png";
/// The folder of PNG frames: `frames/<session>/<camera>/%06d.png`.
pub const FRAMES: &str = "frames";
/// The folder of videos: `videos-raw/<session>/<camera>.mp4`.
pub const VIDEOS: &str = "videos-raw";
/// The folder of ground-truth CSVs: `ground-truth/<session>.csv`.
pub const GROUND_TRUTH: &str = "ground-truth";
/// The localiser's subject tracks (`bkind3d locate`), one `<session>.csv` each.
pub const TRACKS: &str = "bkind3d-locate";

/// `frames/<session>/<camera>` under `root`.
pub fn frame_dir(root: &Path, session: &str, camera: &str) -> PathBuf {
    root.join(FRAMES).join(session).join(camera)
}

/// File name of frame `t` (`%06d.png`).
pub fn frame_file_name(t: usize) -> String {
    format!("{t:06}.png")
}

/// `ground-truth/<session>.csv` under `root`.
pub fn ground_truth_path(root: &Path, session: &str) -> PathBuf {
    root.join(GROUND_TRUTH).join(format!("{session}.csv"))
}

/// The `[bkind3d]` section of `config.toml`: what the model needs to know about the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSection {
    /// Unit of every world length (written `"mm"`, ...).
    pub units: LengthUnit,
    /// Frames per second of every view.
    pub fps: f64,
    /// Centre of the reconstruction cube (world units).
    pub cube_centre: [f64; 3],
    /// Side of the reconstruction cube (world units).
    pub cube_side: f64,
    /// Image size `[width, height]`.
    pub size: [u32; 2],
    /// Suggested gap between the two frames of a training pair.
    pub frame_gap_frames: usize,
}

#[derive(Serialize, Deserialize)]
struct CalibrationSection {
    board_type: String,
}

#[derive(Serialize, Deserialize)]
struct TriangulationSection {
    triangulate: bool,
    cam_regex: String,
}

/// `config.toml` as written (Anipose keys plus `[bkind3d]`).
#[derive(Serialize, Deserialize)]
struct ConfigFile {
    project: String,
    nesting: u32,
    video_extension: String,
    calibration: CalibrationSection,
    triangulation: TriangulationSection,
    bkind3d: SceneSection,
}

/// Writes `config.toml`.
pub fn write_config(root: &Path, project: &str, scene: &SceneSection) -> Result<(), DataError> {
    let file = ConfigFile {
        project: project.to_string(),
        nesting: 1,
        video_extension: "mp4".into(),
        calibration: CalibrationSection {
            board_type: "none (synthetic, exact)".into(),
        },
        triangulation: TriangulationSection {
            triangulate: true,
            cam_regex: "(cam_[0-9]+)".into(),
        },
        bkind3d: scene.clone(),
    };
    write_toml(&root.join(CONFIG), &file)
}

/// Reads the `[bkind3d]` section of `config.toml` in `root`.
pub fn read_scene_section(root: &Path) -> Result<SceneSection, DataError> {
    #[derive(Deserialize)]
    struct Only {
        bkind3d: Option<SceneSection>,
    }
    let path = root.join(CONFIG);
    let text = std::fs::read_to_string(&path).map_err(|e| DataError::io(&path, e))?;
    let only: Only = toml::from_str(&text).map_err(|e| DataError::toml_syntax(&path, e))?;
    only.bkind3d.ok_or_else(|| DataError::Toml { path, message: "missing the [bkind3d] section (units, fps, cube_centre, cube_side, size, frame_gap_frames)".into() })
}

/// Train and test sessions (different subjects), as `split.toml` holds them.
pub use pose::Split;

/// Writes `split.toml` in `root` with the subject of every session.
pub fn write_split(
    root: &Path,
    split: &Split,
    subjects: &BTreeMap<String, String>,
) -> Result<(), DataError> {
    Ok(pose::write_split(&root.join(SPLIT), split, subjects)?)
}

/// Reads `split.toml` in `root`, `None` when absent.
pub fn read_split(root: &Path) -> Result<Option<Split>, DataError> {
    let path = root.join(SPLIT);
    if !path.exists() {
        return Ok(None);
    }
    Ok(Some(pose::read_split(&path)?))
}

fn write_toml<T: Serialize>(path: &Path, value: &T) -> Result<(), DataError> {
    let text = toml::to_string(value).map_err(|source| DataError::TomlEncode {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(files::write_atomic(path, text.as_bytes())?)
}

/// Writes an RGB frame as PNG with the encoder's default settings (fast; encoding dominates
/// generation time).
pub fn write_png(image: &image::RgbImage, path: &Path) -> Result<(), DataError> {
    use image::codecs::png::PngEncoder;
    use image::ImageEncoder;
    let file = std::fs::File::create(path).map_err(|e| DataError::io(path, e))?;
    PngEncoder::new(std::io::BufWriter::new(file))
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| DataError::image(path, e))
}
