//! The synthetic benchmark generator: settings, and the writing of a whole dataset (built in
//! a temporary folder next to the target, renamed into place only when complete).

use crate::arena::Arena;
use crate::motion::{self, Motion};
use crate::render::body::build_body;
use crate::render::{Appearance, FrameScene, RenderedView, Renderer};
use crate::rig_builder::{build_rig, RigSpec};
use crate::skeleton::Skeleton;
use crate::subject::Subject;
use data::project::{SceneSection, Split};
use data::rng::Rng;
use data::video::ffmpeg_available;
use data::DataError;
use geometry::Rig;
use image::RgbImage;
use std::path::{Path, PathBuf};

pub mod distractors;
pub mod dropout;
mod limits;
pub mod miscalibration;
pub mod photometry;
mod readme;
mod write;

pub use crate::realism::Realism;
use distractors::Distractions;
pub use limits::{available_memory, estimate, SynthEstimate};
use limits::{check_limits, check_memory, check_settings, check_split_counts};
pub use limits::{MAX_CAMERAS, MAX_FRAMES, MAX_SESSIONS};
use photometry::Photometry;

/// Everything that determines a synthetic dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthConfig {
    /// `rodent`, `human` or the path of a skeleton TOML file.
    pub skeleton: String,
    /// Sessions, one subject each.
    pub sessions: usize,
    /// Sessions in the test split (`None`: a third, at least one).
    pub test_sessions: Option<usize>,
    /// Sessions in the validation split, on which settings are chosen (`None`: a quarter,
    /// none below 4 sessions).
    pub validation_sessions: Option<usize>,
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
    /// Motion, light and distractors beyond a clean studio ([`Realism::clean`] for none).
    pub realism: Realism,
    /// One camera's written calibration off by a known amount (`None`: the true rig).
    pub miscalibration: Option<miscalibration::Miscalibration>,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            skeleton: "rodent".into(),
            sessions: 8,
            test_sessions: None,
            validation_sessions: None,
            frames: None,
            cameras: 4,
            size: [128, 128],
            seed: 0,
            distortion: false,
            png: true,
            video: false,
            arena: None,
            realism: Realism::default(),
            miscalibration: None,
        }
    }
}

impl SynthConfig {
    /// Sessions in the test split.
    pub fn test_count(&self) -> usize {
        self.test_sessions.unwrap_or((self.sessions / 3).max(1))
    }

    /// Sessions in the validation split.
    pub fn validation_count(&self) -> usize {
        self.validation_sessions.unwrap_or(self.sessions / 4)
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
    /// The cameras, as the views are rendered.
    pub rig: Rig,
    /// The calibration written (`rig` unless [`SynthConfig::miscalibration`] moves a camera).
    pub written_rig: Rig,
    /// The renderer of every view.
    pub renderer: Renderer,
    /// Frames per session.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    rng: Rng,
}

impl Generator {
    /// Validates the settings (counts, sizes, and the memory rendering them needs against
    /// what the system has available) and builds the scene; writes nothing.
    pub fn new(config: &SynthConfig) -> Result<Generator, DataError> {
        check_settings(config)?;
        let skeleton = Skeleton::builtin_or_file(&config.skeleton)?;
        check_split_counts(config)?;
        config.realism.check().map_err(|problem| {
            DataError::setting("realism", format!("synthetic benchmark realism: {problem}"))
        })?;
        let frames = config.frames.unwrap_or(skeleton.scene.frames);
        if frames < 2 {
            return Err(DataError::setting(
                "frames",
                format!("need at least 2 frames per session, got {frames}"),
            ));
        }
        if !config.png && !config.video {
            return Err(DataError::setting(
                "png",
                "choose PNG frames, video, or both",
            ));
        }
        if config.video && !ffmpeg_available() {
            return Err(DataError::ToolNotOnPath {
                tool: "ffmpeg",
                needed_for: "video output",
            });
        }
        if let Some(side) = config.arena {
            if !(side.is_finite() && side > 0.0) {
                return Err(DataError::setting(
                    "arena",
                    format!("arena side must be positive, got {side}"),
                ));
            }
        }
        let estimate = SynthEstimate::of(config, frames, skeleton.len());
        check_limits(config, &estimate)?;
        check_memory(&estimate, config)?;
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
        let written_rig = match &config.miscalibration {
            Some(off) => miscalibration::miscalibrated(&rig, off, &mut rng.fork(7))?,
            None => rig.clone(),
        };
        let appearance = Appearance {
            reflections: config.realism.distractors.reflections as f32,
            shadow_tint: config.realism.imaging.shadow_tint as f32,
        };
        let renderer = Renderer::with_appearance(&rig, &arena, &appearance);
        let fps = skeleton.scene.fps;
        Ok(Generator {
            config: config.clone(),
            skeleton,
            arena,
            rig,
            written_rig,
            renderer,
            frames,
            fps,
            rng,
        })
    }

    /// Session names in order, and their split: train first, then validation, then test.
    pub fn split(&self) -> Split {
        let names: Vec<String> = (0..self.config.sessions).map(session_name).collect();
        let test = self.config.test_count();
        let validation = self.config.validation_count();
        let (rest, test) = names.split_at(self.config.sessions - test);
        let (train, validation) = rest.split_at(rest.len() - validation);
        Split {
            train: train.to_vec(),
            validation: validation.to_vec(),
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
            &self.config.realism.motion,
            self.frames,
            self.fps,
            &mut self.rng.fork(200 + index as u64),
        );
        (subject, motion)
    }

    /// Everything that is rendered of session `index`: its subject and motion, and (with
    /// realism) its distractors and light, drawn from streams of their own.
    pub fn recording(&self, index: usize) -> Recording {
        let (subject, motion) = self.session(index);
        let realism = &self.config.realism;
        let distractions = Distractions::draw(
            &realism.distractors,
            &self.skeleton,
            &subject,
            &self.arena,
            &motion,
            self.fps,
            &mut self.rng.fork(300 + index as u64),
        );
        let light = (!realism.is_clean()).then(|| {
            Photometry::draw(
                &realism.imaging,
                self.rig.len(),
                self.frames,
                self.fps,
                &mut self.rng.fork(400 + index as u64),
            )
        });
        let dropped = dropout::dropped_frames(
            realism.imaging.dropped,
            self.frames,
            self.fps,
            &mut self.rng.fork(500 + index as u64),
        );
        Recording {
            subject,
            motion,
            distractions,
            light,
            dropped,
        }
    }

    /// The `[bkind3d]` section for this dataset. The cube (side: the arena's) is centred on
    /// the volume the cameras are framed on, the arena floor up to the agent's height: the
    /// subject then starts at the cube's middle height, where the keypoints start (a cube at
    /// half the arena's side above the floor left a rodent in its bottom tenth, see README).
    pub fn scene_section(&self) -> SceneSection {
        SceneSection {
            units: self.skeleton.units,
            fps: self.fps,
            cube_centre: [0.0, 0.0, self.skeleton.scene.agent_height / 2.0],
            cube_side: self.arena.side,
            size: self.config.size,
            frame_gap_frames: self.skeleton.scene.frame_gap,
        }
    }

    /// Renders frame `t` of a recording in every view, as the dataset holds it.
    pub fn render_frame(&self, recording: &Recording, t: usize) -> Vec<RgbImage> {
        self.render_views(recording, t)
            .into_iter()
            .map(|v| v.image)
            .collect()
    }

    /// [`Generator::render_frame`] with the subject's coverage of every pixel (the distractors
    /// are not the subject).
    pub fn render_views(&self, recording: &Recording, t: usize) -> Vec<RenderedView> {
        let body = build_body(
            &self.skeleton,
            &recording.subject,
            &recording.motion.poses[t],
        );
        let extras = recording.distractions.primitives(t);
        let mut views = self.renderer.render_scene(&FrameScene {
            body: &body,
            extras: &extras,
        });
        if let Some(light) = &recording.light {
            for (camera, view) in views.iter_mut().enumerate() {
                light.apply(&mut view.image, camera, t);
            }
        }
        if recording.dropped.get(t) == Some(&true) {
            if let Some(view) = views.first_mut() {
                view.image.fill(0);
            }
        }
        views
    }
}

/// One session as it is rendered.
pub struct Recording {
    /// The session's subject.
    pub subject: Subject,
    /// Its motion (the ground truth).
    pub motion: Motion,
    /// Its distractors.
    pub distractions: Distractions,
    /// Its light and cameras' response (none in the clean benchmark).
    pub light: Option<Photometry>,
    /// Per frame, whether the first camera lost it (recorded black; [`dropout`]).
    pub dropped: Vec<bool>,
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
