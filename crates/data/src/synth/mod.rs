//! The synthetic benchmark generator: settings, and the writing of a whole dataset (built in
//! a temporary folder next to the target, renamed into place only when complete).

use crate::arena::Arena;
use crate::error::DataError;
use crate::motion::{self, Motion};
use crate::project::{SceneSection, Split};
use crate::render::body::build_body;
use crate::render::Renderer;
use crate::rig_builder::{build_rig, RigSpec};
use crate::rng::Rng;
use crate::skeleton::Skeleton;
use crate::subject::Subject;
use crate::video::ffmpeg_available;
use geometry::Rig;
use image::RgbImage;
use std::path::{Path, PathBuf};

mod readme;
mod write;

/// Everything that determines a synthetic dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthConfig {
    /// `rodent`, `human` or the path of a skeleton TOML file.
    pub skeleton: String,
    /// Sessions, one subject each.
    pub sessions: usize,
    /// Sessions in the test split (`None`: a third, at least one).
    pub test_sessions: Option<usize>,
    /// Frames per session (`None`: the preset's).
    pub frames: Option<usize>,
    /// Cameras on a ring around the arena.
    pub cameras: usize,
    /// Image size `[width, height]`.
    pub size: [u32; 2],
    /// Seed of every random draw (the same seed and version give byte-identical files).
    pub seed: u64,
    /// Lens distortion on the cameras.
    pub distortion: bool,
    /// Write `frames/<session>/<cam>/%06d.png`.
    pub png: bool,
    /// Write `videos-raw/<session>/<cam>.mp4` (needs ffmpeg).
    pub video: bool,
    /// Arena side override, world units.
    pub arena: Option<f64>,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            skeleton: "rodent".into(),
            sessions: 6,
            test_sessions: None,
            frames: None,
            cameras: 4,
            size: [128, 128],
            seed: 0,
            distortion: false,
            png: true,
            video: false,
            arena: None,
        }
    }
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthSummary {
    /// The dataset folder.
    pub root: PathBuf,
    /// The skeleton's name.
    pub skeleton: String,
    /// Number of joints.
    pub joints: usize,
    /// Frames of every session.
    pub frames_per_session: usize,
    /// The train / test split written.
    pub split: Split,
    /// The `[bkind3d]` scene section written.
    pub scene: SceneSection,
}

/// A prepared generator: skeleton, scene, rig and renderer, before anything is written.
pub struct Generator {
    /// The settings it was built from.
    pub config: SynthConfig,
    /// The agent's skeleton.
    pub skeleton: Skeleton,
    /// The arena (floor, walls).
    pub arena: Arena,
    /// The cameras.
    pub rig: Rig,
    /// The renderer of every view.
    pub renderer: Renderer,
    /// Frames per session.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    rng: Rng,
}

impl Generator {
    /// Validates the settings and builds the scene; writes nothing.
    pub fn new(config: &SynthConfig) -> Result<Generator, DataError> {
        let skeleton = Skeleton::builtin_or_file(&config.skeleton)?;
        if config.sessions < 2 {
            return Err(DataError::Config(format!(
                "need at least 2 sessions (train and test), got {}",
                config.sessions
            )));
        }
        let test = config.test_sessions.unwrap_or((config.sessions / 3).max(1));
        if test == 0 || test >= config.sessions {
            return Err(DataError::Config(format!(
                "test sessions must be between 1 and {}, got {test}",
                config.sessions - 1
            )));
        }
        let frames = config.frames.unwrap_or(skeleton.scene.frames);
        if frames < 2 {
            return Err(DataError::Config(format!(
                "need at least 2 frames per session, got {frames}"
            )));
        }
        if !config.png && !config.video {
            return Err(DataError::Config(
                "choose PNG frames, video, or both".into(),
            ));
        }
        if config.video && !ffmpeg_available() {
            return Err(DataError::Config(
                "video output needs the `ffmpeg` binary on PATH (e.g. `apt-get install ffmpeg`)"
                    .into(),
            ));
        }
        if let Some(side) = config.arena {
            if !(side.is_finite() && side > 0.0) {
                return Err(DataError::Config(format!(
                    "arena side must be positive, got {side}"
                )));
            }
        }
        let arena = Arena::from_defaults(&skeleton.scene, config.arena);
        let rng = Rng::new(config.seed);
        let spec = RigSpec {
            cameras: config.cameras,
            size: config.size,
            distance: skeleton.scene.camera_distance,
            height: skeleton.scene.camera_height,
            azimuth: skeleton.scene.camera_azimuth,
            agent_height: skeleton.scene.agent_height,
            distortion: config.distortion,
        };
        let rig = build_rig(&arena, &spec, &mut rng.fork(1))?;
        let renderer = Renderer::new(&rig, &arena);
        let fps = skeleton.scene.fps;
        Ok(Generator {
            config: config.clone(),
            skeleton,
            arena,
            rig,
            renderer,
            frames,
            fps,
            rng,
        })
    }

    /// Session names in order, and their split.
    pub fn split(&self) -> Split {
        let names: Vec<String> = (0..self.config.sessions).map(session_name).collect();
        let test = self
            .config
            .test_sessions
            .unwrap_or((self.config.sessions / 3).max(1));
        let (train, test) = names.split_at(self.config.sessions - test);
        Split {
            train: train.to_vec(),
            test: test.to_vec(),
        }
    }

    /// The subject and motion of session `index` (deterministic in the seed).
    pub fn session(&self, index: usize) -> (Subject, Motion) {
        let subject = Subject::draw(
            &self.skeleton,
            &subject_name(index),
            &mut self.rng.fork(100 + index as u64),
        );
        let motion = motion::generate(
            &self.skeleton,
            &subject,
            &self.arena,
            self.frames,
            self.fps,
            &mut self.rng.fork(200 + index as u64),
        );
        (subject, motion)
    }

    /// The `[bkind3d]` section for this dataset.
    pub fn scene_section(&self) -> SceneSection {
        SceneSection {
            units: self.skeleton.units,
            fps: self.fps,
            cube_centre: [0.0, 0.0, self.arena.side / 2.0],
            cube_side: self.arena.side,
            size: self.config.size,
            frame_gap_frames: self.skeleton.scene.frame_gap,
        }
    }

    /// Renders frame `t` of a session in every view.
    pub fn render_frame(&self, subject: &Subject, motion: &Motion, t: usize) -> Vec<RgbImage> {
        self.renderer
            .render(&build_body(&self.skeleton, subject, &motion.poses[t]))
    }
}

/// Name of session `index` (one subject per session): `s01-d1`, `s02-d1`, ...
pub fn session_name(index: usize) -> String {
    format!("s{:02}-d1", index + 1)
}

fn subject_name(index: usize) -> String {
    format!("subject{:02}", index + 1)
}

/// A few frames for the contact sheet, evenly spaced from the first to the last
/// (`frames >= 2`).
fn sheet_frames(frames: usize) -> Vec<usize> {
    let rows = frames.min(4);
    (0..rows).map(|r| r * (frames - 1) / (rows - 1)).collect()
}

/// Generates the dataset described by `config` into `out`.
pub fn generate(
    config: &SynthConfig,
    out: &Path,
    overwrite: bool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<SynthSummary, DataError> {
    Generator::new(config)?.write(out, overwrite, progress)
}
