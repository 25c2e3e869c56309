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
pub mod photometry;
mod readme;
mod write;

pub use crate::realism::Realism;
use distractors::Distractions;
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

/// What generating a dataset needs, estimated from its settings before anything is built
/// (figures measured on the renderer and the PNG encoder; see [`SynthEstimate::of`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthEstimate {
    /// Frames per session.
    pub frames: usize,
    /// Frame sets in all (sessions x frames).
    pub frame_sets: u128,
    /// Images in all (frame sets x cameras).
    pub images: u128,
    /// Bytes written: PNG frames and/or videos, ground truth, the rest.
    pub disk_bytes: u128,
    /// Peak memory of the generator: the renderer's per-camera ray grids and backgrounds,
    /// the frames in flight, the contact sheet and one session's motion.
    pub memory_bytes: u128,
}

/// Bytes per pixel the renderer keeps per camera (its pixel-corner rays, background and floor
/// points, and the buffers it builds them with): 50-53 measured at 2048x2048.
const RENDERER_BYTES_PER_PIXEL: u128 = 56;
/// Bytes per pixel of a frame in flight (image, coverage, the copy a video encoder takes).
const FRAME_BYTES_PER_PIXEL: u128 = 8;
/// Bytes of motion (angles, poses, ground truth) per joint and frame of a session.
const MOTION_BYTES_PER_JOINT_FRAME: u128 = 600;

impl SynthEstimate {
    /// The estimate for `config` with `frames` frames per session of a `joints`-joint
    /// skeleton. PNG bytes per image: 800 + 1.2 per pixel up to 128x128 (measured 20 KB at
    /// 128x128, 2 KB at 32x32), falling as pixels^-0.24 above (0.65 bytes/pixel measured at
    /// 512x512, 0.32 at 2048x2048); video: about 0.1 byte per pixel per frame.
    pub fn of(config: &SynthConfig, frames: usize, joints: usize) -> SynthEstimate {
        let pixels = u128::from(config.size[0]) * u128::from(config.size[1]);
        let cameras = config.cameras as u128;
        let sessions = config.sessions as u128;
        let frame_sets = sessions * frames as u128;
        let images = frame_sets * cameras;
        let png_per_image = {
            let p = pixels as f64;
            let per_pixel = if p <= 16384.0 {
                1.2
            } else {
                1.2 * (16384.0 / p).powf(0.24)
            };
            (800.0 + per_pixel * p) as u128
        };
        let video_per_image = 100 + pixels / 10;
        let mut disk = 0u128;
        if config.png {
            disk += images.saturating_mul(png_per_image);
        }
        if config.video {
            disk += images.saturating_mul(video_per_image);
        }
        // Ground truth: about 19 characters per coordinate.
        disk += frame_sets * joints as u128 * 3 * 19;
        // Calibration, config, README, contact sheet (5 rows of every view, PNG).
        disk += 64 * 1024 + 5 * cameras * png_per_image;
        let in_flight = (frames.min(write::CHUNK) as u128) * cameras * pixels;
        let memory = cameras * pixels * RENDERER_BYTES_PER_PIXEL
            + in_flight * FRAME_BYTES_PER_PIXEL
            + 2 * 5 * cameras * pixels * 3
            + frames as u128 * joints as u128 * MOTION_BYTES_PER_JOINT_FRAME;
        SynthEstimate {
            frames,
            frame_sets,
            images,
            disk_bytes: disk,
            memory_bytes: memory,
        }
    }

    /// A one-line description: frame sets, images, disk and memory.
    pub fn describe(&self) -> String {
        format!(
            "{} frame sets, {} images: about {} on disk and {} of memory",
            self.frame_sets,
            self.images,
            human_bytes(self.disk_bytes),
            human_bytes(self.memory_bytes)
        )
    }
}

/// `bytes` with a binary unit (KiB ... EiB), 3 significant digits.
pub fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// Bytes of memory the system can still give (`MemAvailable` of `/proc/meminfo`); `None`
/// where that is not known.
pub fn available_memory() -> Option<u128> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Most cameras a synthetic rig may have.
pub const MAX_CAMERAS: usize = 1024;
/// Most sessions a synthetic dataset may have.
pub const MAX_SESSIONS: usize = 100_000;
/// Most frames a session may have (a day at 30 fps is 2.6 million).
pub const MAX_FRAMES: usize = 100_000_000;

/// Checks the settings that need no skeleton or scene (counts, sizes).
fn check_settings(config: &SynthConfig) -> Result<(), DataError> {
    if config.sessions < 2 {
        return Err(DataError::Config(format!(
            "need at least 2 sessions (train and test), got {}",
            config.sessions
        )));
    }
    if config.cameras < 2 {
        return Err(DataError::Config(format!(
            "need at least 2 cameras, got {}",
            config.cameras
        )));
    }
    let [width, height] = config.size;
    if width < 16 || height < 16 || width > 8192 || height > 8192 {
        return Err(DataError::Config(format!(
            "image size {width}x{height} is out of range (16 to 8192 pixels per side)"
        )));
    }
    Ok(())
}

/// At least one test and one train session, the validation sessions besides.
fn check_split_counts(config: &SynthConfig) -> Result<(), DataError> {
    let test = config.test_count();
    if test == 0 || test >= config.sessions {
        return Err(DataError::Config(format!(
            "test sessions must be between 1 and {}, got {test}",
            config.sessions - 1
        )));
    }
    let validation = config.validation_count();
    if test + validation >= config.sessions {
        return Err(DataError::Config(format!(
            "{test} test and {validation} validation sessions leave no train session of {}",
            config.sessions
        )));
    }
    Ok(())
}

/// Refuses counts beyond the generator's limits, saying what they would need.
fn check_limits(config: &SynthConfig, estimate: &SynthEstimate) -> Result<(), DataError> {
    if estimate.frames < 2 {
        return Err(DataError::Config(format!(
            "need at least 2 frames per session, got {}",
            estimate.frames
        )));
    }
    check_split_counts(config)?;
    let over = if config.sessions > MAX_SESSIONS {
        Some(format!(
            "{} sessions is more than the {MAX_SESSIONS} a synthetic dataset may have",
            config.sessions
        ))
    } else if config.cameras > MAX_CAMERAS {
        Some(format!(
            "{} cameras is more than the {MAX_CAMERAS} a synthetic rig may have",
            config.cameras
        ))
    } else if estimate.frames > MAX_FRAMES {
        Some(format!(
            "{} frames per session is more than the {MAX_FRAMES} a session may have",
            estimate.frames
        ))
    } else {
        None
    };
    match over {
        Some(problem) => Err(DataError::Config(format!(
            "{problem} ({})",
            estimate.describe()
        ))),
        None => Ok(()),
    }
}

/// The estimate of what generating `config` needs (its skeleton read for the frame count and
/// joints), after the counts and sizes are checked against the generator's limits and the
/// memory against what the system has available.
pub fn estimate(config: &SynthConfig) -> Result<SynthEstimate, DataError> {
    check_settings(config)?;
    let skeleton = Skeleton::builtin_or_file(&config.skeleton)?;
    let frames = config.frames.unwrap_or(skeleton.scene.frames);
    let estimate = SynthEstimate::of(config, frames, skeleton.len());
    check_limits(config, &estimate)?;
    check_memory(&estimate, config)?;
    Ok(estimate)
}

/// Refuses an estimate that needs more memory than the system has available.
fn check_memory(estimate: &SynthEstimate, config: &SynthConfig) -> Result<(), DataError> {
    let Some(available) = available_memory() else {
        return Ok(());
    };
    if estimate.memory_bytes > available {
        return Err(DataError::Config(format!(
            "{} cameras at {}x{} with {} frames per session need about {} of memory to render, \
             this machine has {} available: use fewer cameras, a smaller --size or fewer --frames",
            config.cameras,
            config.size[0],
            config.size[1],
            estimate.frames,
            human_bytes(estimate.memory_bytes),
            human_bytes(available)
        )));
    }
    Ok(())
}

impl Generator {
    /// Validates the settings (counts, sizes, and the memory rendering them needs against
    /// what the system has available) and builds the scene; writes nothing.
    pub fn new(config: &SynthConfig) -> Result<Generator, DataError> {
        check_settings(config)?;
        let skeleton = Skeleton::builtin_or_file(&config.skeleton)?;
        if config.sessions < 2 {
            return Err(DataError::Config(format!(
                "need at least 2 sessions (train and test), got {}",
                config.sessions
            )));
        }
        check_split_counts(config)?;
        config.realism.check().map_err(|problem| {
            DataError::Config(format!("synthetic benchmark realism: {problem}"))
        })?;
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
        Recording {
            subject,
            motion,
            distractions,
            light,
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
