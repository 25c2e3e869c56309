//! Video through the `ffmpeg` / `ffprobe` binaries. This file: MP4 writing (raw RGB frames
//! piped to libx264, single-threaded with bit-exact flags so that the same frames give the
//! same file); reading lives in the submodules.

pub mod cache;
pub mod decode;
pub mod probe;
pub mod stream;

pub use cache::FrameCache;
pub use decode::{decode_range, FrameReader};
pub use probe::{probe, VideoInfo};
pub use stream::VideoStream;

use crate::error::DataError;
use image::RgbImage;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// True when an `ffmpeg` binary can be run.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// One video being encoded.
pub struct VideoWriter {
    child: Child,
    path: PathBuf,
}

impl VideoWriter {
    /// Starts encoding `width` x `height` frames at `fps` into `path`.
    pub fn spawn(path: &Path, size: [u32; 2], fps: f64) -> Result<VideoWriter, DataError> {
        let fail = |message: String| DataError::Video {
            path: path.to_path_buf(),
            message,
        };
        let pixel_format = if size[0].is_multiple_of(2) && size[1].is_multiple_of(2) {
            "yuv420p"
        } else {
            "yuv444p"
        };
        let child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-s", &format!("{}x{}", size[0], size[1]), "-r", &format!("{fps}"), "-i", "-"])
            .args(["-c:v", "libx264", "-preset", "medium", "-crf", "15", "-pix_fmt", pixel_format, "-threads", "1"])
            .args(["-fflags", "+bitexact", "-flags:v", "+bitexact", "-map_metadata", "-1"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| fail(format!("cannot run ffmpeg ({e}); install it (e.g. `apt-get install ffmpeg`) or write PNG frames only")))?;
        Ok(VideoWriter {
            child,
            path: path.to_path_buf(),
        })
    }

    /// Appends one frame.
    pub fn push(&mut self, frame: &RgbImage) -> Result<(), DataError> {
        let stdin = self.child.stdin.as_mut().ok_or_else(|| DataError::Video {
            path: self.path.clone(),
            message: "ffmpeg input closed".into(),
        })?;
        stdin
            .write_all(frame.as_raw())
            .map_err(|e| DataError::Video {
                path: self.path.clone(),
                message: format!("ffmpeg stopped reading frames: {e}"),
            })
    }

    /// Closes the input and waits for ffmpeg to finish the file.
    pub fn finish(mut self) -> Result<(), DataError> {
        drop(self.child.stdin.take());
        let output = self
            .child
            .wait_with_output()
            .map_err(|e| DataError::Video {
                path: self.path.clone(),
                message: e.to_string(),
            })?;
        if output.status.success() {
            Ok(())
        } else {
            Err(DataError::Video {
                path: self.path,
                message: format!(
                    "ffmpeg failed: {}",
                    String::from_utf8_lossy(&output.stderr).trim()
                ),
            })
        }
    }
}
