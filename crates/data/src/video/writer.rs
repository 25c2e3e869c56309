//! The project's one MP4 writer: raw RGB frames piped to ffmpeg's libx264 (single-threaded,
//! bit-exact flags, so that the same frames give the same file), written to a temporary beside
//! the target and renamed into place when complete.

use crate::error::DataError;
use image::RgbImage;
use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// What to do with an odd width or height, which 4:2:0 chroma cannot encode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OddSize {
    /// Keep the exact size with 4:4:4 chroma (frames decode back at the size written: what
    /// datasets need; fewer players show it).
    FullChroma,
    /// Pad to even sides with white and use 4:2:0 (plays in every browser: what pictures for
    /// people need). Even sizes are never padded.
    PadWhite,
}

/// One video being encoded.
pub struct VideoWriter {
    child: Option<Child>,
    temporary: PathBuf,
    path: PathBuf,
    size: [u32; 2],
    encoded: [u32; 2],
}

/// The constant rate factor of videos bkind3d writes for people to look at (nearly lossless).
pub const QUALITY_CRF: u8 = 15;

/// Bytes of an H.264 video of `frames` frames of `size`, estimated before it is encoded (to
/// check the free space): 100 bytes plus 0.1 byte per pixel per frame, what synthetic
/// recordings measured at CRF 15 and above (flat scenes and enlarged frames take less).
pub fn encoded_bytes(size: [u32; 2], frames: usize) -> u128 {
    let pixels = u128::from(size[0]) * u128::from(size[1]);
    (frames as u128).saturating_mul(100 + pixels / 10)
}

impl VideoWriter {
    /// Starts encoding frames of `size` (`[width, height]`) at `fps` into `path` (its
    /// temporary, until [`VideoWriter::finish`]), at constant rate factor [`QUALITY_CRF`].
    pub fn spawn(
        path: &Path,
        size: [u32; 2],
        fps: f64,
        odd: OddSize,
    ) -> Result<VideoWriter, DataError> {
        VideoWriter::spawn_with_crf(path, size, fps, odd, QUALITY_CRF)
    }

    /// [`VideoWriter::spawn`] at H.264 constant rate factor `crf` (0-51, lower is better).
    pub fn spawn_with_crf(
        path: &Path,
        size: [u32; 2],
        fps: f64,
        odd: OddSize,
        crf: u8,
    ) -> Result<VideoWriter, DataError> {
        let fail = |message: String| DataError::Video {
            path: path.to_path_buf(),
            message,
        };
        if size.contains(&0) || !(fps.is_finite() && fps > 0.0) {
            return Err(fail(format!(
                "cannot encode {}x{} frames at {fps} fps",
                size[0], size[1]
            )));
        }
        let even = size.iter().all(|s| s.is_multiple_of(2));
        let (encoded, pixel_format) = match (even, odd) {
            (true, _) => (size, "yuv420p"),
            (false, OddSize::FullChroma) => (size, "yuv444p"),
            (false, OddSize::PadWhite) => (size.map(|s| s.div_ceil(2) * 2), "yuv420p"),
        };
        files::check_replaceable_file(path).map_err(|e| files::WriteError::new(path, e))?;
        let temporary = files::temporary_path(path);
        let mut command = Command::new("ffmpeg");
        // The encoder dies with the thread that started it, so that no ffmpeg outlives
        // bkind3d (killed, or ended at once by a second Ctrl-C).
        // SAFETY: prctl is async-signal-safe and changes only the child's own settings.
        unsafe {
            command.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == -1 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = command
            .args([
                "-hide_banner",
                "-loglevel",
                "error",
                "-y",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
            ])
            .args([
                "-s",
                &format!("{}x{}", encoded[0], encoded[1]),
                "-r",
                &format!("{fps}"),
                "-i",
                "-",
            ])
            .args([
                "-c:v",
                "libx264",
                "-preset",
                "medium",
                "-crf",
                &crf.to_string(),
                "-pix_fmt",
                pixel_format,
                "-threads",
                "1",
            ])
            .args([
                "-fflags",
                "+bitexact",
                "-flags:v",
                "+bitexact",
                "-map_metadata",
                "-1",
            ])
            .arg(&temporary)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| DataError::ToolMissing {
                path: path.to_path_buf(),
                tool: "ffmpeg",
                source,
            })?;
        Ok(VideoWriter {
            child: Some(child),
            temporary,
            path: path.to_path_buf(),
            size,
            encoded,
        })
    }

    /// Appends one frame, which must have the size the writer was started with.
    pub fn push(&mut self, frame: &RgbImage) -> Result<(), DataError> {
        let fail = |message: String| DataError::Video {
            path: self.path.clone(),
            message,
        };
        if [frame.width(), frame.height()] != self.size {
            return Err(fail(format!(
                "frame of {}x{} pixels in a {}x{} video",
                frame.width(),
                frame.height(),
                self.size[0],
                self.size[1]
            )));
        }
        let stdin = self
            .child
            .as_mut()
            .and_then(|c| c.stdin.as_mut())
            .ok_or_else(|| fail("ffmpeg input closed".into()))?;
        let written = if self.encoded == self.size {
            stdin.write_all(frame.as_raw())
        } else {
            let mut canvas =
                RgbImage::from_pixel(self.encoded[0], self.encoded[1], image::Rgb([255; 3]));
            image::imageops::replace(&mut canvas, frame, 0, 0);
            stdin.write_all(canvas.as_raw())
        };
        written.map_err(|source| self.encoder_ended(source))
    }

    /// The error of ffmpeg refusing a frame: what ffmpeg said as it ended (its exit status
    /// and error output), rather than the broken pipe it left.
    fn encoder_ended(&mut self, source: std::io::Error) -> DataError {
        let Some(mut child) = self.child.take() else {
            return DataError::VideoIo {
                path: self.path.clone(),
                what: "ffmpeg stopped reading frames",
                source,
            };
        };
        drop(child.stdin.take());
        let ended = child.wait_with_output();
        let _ = std::fs::remove_file(&self.temporary);
        match ended {
            Ok(output) => DataError::Video {
                path: self.path.clone(),
                message: format!(
                    "ffmpeg stopped reading frames ({}): {}",
                    output.status,
                    match String::from_utf8_lossy(&output.stderr).trim() {
                        "" => "it printed nothing".to_string(),
                        said => said.to_string(),
                    }
                ),
            },
            Err(_) => DataError::VideoIo {
                path: self.path.clone(),
                what: "ffmpeg stopped reading frames",
                source,
            },
        }
    }

    /// Closes the input, waits for ffmpeg to finish the file and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf, DataError> {
        let fail = |message: String| DataError::Video {
            path: self.path.clone(),
            message,
        };
        let mut child = self
            .child
            .take()
            .ok_or_else(|| fail("already finished".into()))?;
        drop(child.stdin.take());
        let output = child
            .wait_with_output()
            .map_err(|source| DataError::VideoIo {
                path: self.path.clone(),
                what: "waiting for ffmpeg",
                source,
            })?;
        if !output.status.success() {
            let _ = std::fs::remove_file(&self.temporary);
            return Err(fail(format!(
                "ffmpeg failed: {}",
                String::from_utf8_lossy(&output.stderr).trim()
            )));
        }
        files::commit(&self.temporary, &self.path)?;
        Ok(self.path.clone())
    }
}

impl Drop for VideoWriter {
    /// An unfinished video (an error or an interrupt midway) leaves no file behind.
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_video_is_estimated_at_a_tenth_of_a_byte_per_pixel_and_frame() {
        assert_eq!(encoded_bytes([640, 480], 30), 30 * (100 + 30_720));
        assert_eq!(encoded_bytes([0, 0], 5), 500);
        // The largest sizes and counts do not overflow.
        let side = u128::from(u32::MAX);
        assert_eq!(
            encoded_bytes([u32::MAX; 2], usize::MAX),
            usize::MAX as u128 * (100 + side * side / 10)
        );
    }
}
