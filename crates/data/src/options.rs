//! How a dataset folder is opened: its [`Layout`] (detected or forced) and the
//! [`OpenOptions`] a run keeps in its `config.toml` to reopen the data the same way.

use crate::error::DataError;
use std::fmt;
use std::str::FromStr;

/// A dataset layout, as `--layout` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Recognize the layout from the folder's contents.
    Auto,
    /// What `bkind3d synth` writes: an Anipose-like project with `frames/` PNG folders
    /// (or only `videos-raw/`), ground truth, split and a `[bkind3d]` scene section.
    Synthetic,
    /// An Anipose project: `config.toml`, `.../videos-raw/*.<ext>`, `calibration/calibration.toml`.
    Anipose,
    /// Rat7M: `mocap-sX-dY.mat` and `sX-dY-cameraN-START.mp4` video chunks.
    Rat7m,
    /// Human3.6M as h36m-fetch lays it out: `S*/<Action>/annot.h5`, JPEG image sequences,
    /// per-subject `calibration.toml` (needs the `h36m` feature).
    H36m,
}

impl Layout {
    /// The name `--layout` takes.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Auto => "auto",
            Layout::Synthetic => "synthetic",
            Layout::Anipose => "anipose",
            Layout::Rat7m => "rat7m",
            Layout::H36m => "h36m",
        }
    }
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Layout {
    type Err = DataError;

    fn from_str(s: &str) -> Result<Layout, DataError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Layout::Auto),
            "synthetic" | "synth" => Ok(Layout::Synthetic),
            "anipose" => Ok(Layout::Anipose),
            "rat7m" => Ok(Layout::Rat7m),
            "h36m" | "human36m" => Ok(Layout::H36m),
            other => Err(DataError::setting(
                "layout",
                format!("unknown layout `{other}`: use auto, synthetic, anipose, rat7m or h36m"),
            )),
        }
    }
}

/// How to open a dataset (a run's `config.toml` keeps the options it was trained with).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpenOptions {
    /// The layout to read the folder as (`Auto`: detected from its contents).
    pub layout: Layout,
    /// Deliver every frame at this `[width, height]` (cameras adjusted to match); `None`:
    /// the recorded size.
    pub size: Option<[u32; 2]>,
    /// Byte budget of the decoded-frame cache shared by all video sessions.
    pub cache_bytes: usize,
    /// Side of the reconstruction cube (world units), over what the project or layout says.
    pub cube_side: Option<f64>,
    /// Centre of the reconstruction cube (world units), over what the project or layout says.
    pub cube_centre: Option<[f64; 3]>,
    /// Side of the subject-centred cube (world units), over the localiser tracks' suggestion.
    pub subject_side: Option<f64>,
    /// Folder of the localiser's subject tracks (`<session>.csv`, `bkind3d locate`); `None`:
    /// `bkind3d-locate/` in the dataset folder, when it exists.
    pub tracks: Option<std::path::PathBuf>,
    /// Subjects of the test split for layouts that derive it from subject names (Rat7M:
    /// `s5`, Human3.6M: `S9`, `S11`); `None`: the paper's.
    pub test_subjects: Option<Vec<String>>,
    /// Rat7M: keep every n-th mocap sample (the paper evaluates every 240th); 1 keeps all.
    pub rat7m_frame_step: usize,
    /// Human3.6M: keep every n-th annotated frame of test-subject sessions (the paper: 16);
    /// 1 keeps all.
    pub h36m_test_frame_step: usize,
    /// Leave out sessions that cannot be read, recording why in
    /// [`Dataset::warnings`](crate::Dataset::warnings),
    /// instead of failing (what `data info` does to list every problem).
    pub skip_bad_sessions: bool,
    /// Keep only these cameras (at least 2, by name; kept in rig order); `None`: every
    /// camera.
    pub cameras: Option<Vec<String>>,
}

impl Default for OpenOptions {
    fn default() -> Self {
        OpenOptions {
            layout: Layout::Auto,
            size: None,
            cache_bytes: 512 << 20,
            cube_side: None,
            cube_centre: None,
            subject_side: None,
            tracks: None,
            test_subjects: None,
            rat7m_frame_step: 1,
            h36m_test_frame_step: 1,
            skip_bad_sessions: false,
            cameras: None,
        }
    }
}
