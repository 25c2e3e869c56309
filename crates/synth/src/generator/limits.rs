//! What a synthetic dataset may be and what generating it costs: the settings checked
//! against the generator's limits (counts, sizes, the split), and the disk and memory a
//! generation needs, estimated before anything is built and checked against what the
//! system has available.

use super::{write, SynthConfig};
use crate::skeleton::Skeleton;
use data::DataError;
use files::human_bytes;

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
        let mut disk = 0u128;
        if config.png {
            disk += images.saturating_mul(png_per_image);
        }
        if config.video {
            disk += cameras.saturating_mul(
                sessions.saturating_mul(data::video::encoded_bytes(config.size, frames)),
            );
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
pub(super) fn check_settings(config: &SynthConfig) -> Result<(), DataError> {
    if config.sessions < 2 {
        return Err(DataError::setting(
            "sessions",
            format!(
                "need at least 2 sessions (train and test), got {}",
                config.sessions
            ),
        ));
    }
    if config.cameras < 2 {
        return Err(DataError::setting(
            "cameras",
            format!("need at least 2 cameras, got {}", config.cameras),
        ));
    }
    let [width, height] = config.size;
    if width < 16 || height < 16 || width > 8192 || height > 8192 {
        return Err(DataError::setting(
            "size",
            format!("image size {width}x{height} is out of range (16 to 8192 pixels per side)"),
        ));
    }
    Ok(())
}

/// At least one test and one train session, the validation sessions besides.
pub(super) fn check_split_counts(config: &SynthConfig) -> Result<(), DataError> {
    let test = config.test_count();
    if test == 0 || test >= config.sessions {
        return Err(DataError::setting(
            "test_sessions",
            format!(
                "test sessions must be between 1 and {}, got {test}",
                config.sessions - 1
            ),
        ));
    }
    let validation = config.validation_count();
    if test + validation >= config.sessions {
        return Err(DataError::setting(
            "validation_sessions",
            format!(
                "{test} test and {validation} validation sessions leave no train session of {}",
                config.sessions
            ),
        ));
    }
    Ok(())
}

/// Refuses counts beyond the generator's limits, saying what they would need.
pub(super) fn check_limits(
    config: &SynthConfig,
    estimate: &SynthEstimate,
) -> Result<(), DataError> {
    if estimate.frames < 2 {
        return Err(DataError::setting(
            "frames",
            format!(
                "need at least 2 frames per session, got {}",
                estimate.frames
            ),
        ));
    }
    check_split_counts(config)?;
    let over = if config.sessions > MAX_SESSIONS {
        Some((
            "sessions",
            format!(
                "{} sessions is more than the {MAX_SESSIONS} a synthetic dataset may have",
                config.sessions
            ),
        ))
    } else if config.cameras > MAX_CAMERAS {
        Some((
            "cameras",
            format!(
                "{} cameras is more than the {MAX_CAMERAS} a synthetic rig may have",
                config.cameras
            ),
        ))
    } else if estimate.frames > MAX_FRAMES {
        Some((
            "frames",
            format!(
                "{} frames per session is more than the {MAX_FRAMES} a session may have",
                estimate.frames
            ),
        ))
    } else {
        None
    };
    match over {
        Some((setting, problem)) => Err(DataError::setting(
            setting,
            format!("{problem} ({})", estimate.describe()),
        )),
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
pub(super) fn check_memory(
    estimate: &SynthEstimate,
    config: &SynthConfig,
) -> Result<(), DataError> {
    let Some(available) = available_memory() else {
        return Ok(());
    };
    if estimate.memory_bytes > available {
        return Err(DataError::setting(
            "cameras",
            format!(
            "{} cameras at {}x{} with {} frames per session need about {} of memory to render, \
             this machine has {} available: use fewer cameras, a smaller --size or fewer --frames",
            config.cameras,
            config.size[0],
            config.size[1],
            estimate.frames,
            human_bytes(estimate.memory_bytes),
            human_bytes(available)
        ),
        ));
    }
    Ok(())
}
