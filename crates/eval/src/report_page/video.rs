//! An mp4 of frame strips through the `ffmpeg` binary (raw RGB piped to its standard input,
//! H.264, written to a temporary file then renamed).

use super::ReportPageError;
use image::RgbImage;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// Encodes `frames` (all of one size; odd sizes are padded white to even) at `fps` into
/// `path`.
pub fn write_video(
    path: &Path,
    frames: impl IntoIterator<Item = RgbImage>,
    fps: f64,
) -> Result<(), ReportPageError> {
    let failure = |problem: String| ReportPageError::Video {
        path: path.to_path_buf(),
        problem,
    };
    let mut frames = frames.into_iter().peekable();
    let Some(first) = frames.peek() else {
        return Err(failure("no frames".into()));
    };
    let (width, height) = (
        first.width().div_ceil(2) * 2,
        first.height().div_ceil(2) * 2,
    );
    let temporary = path.with_extension(format!("tmp-{}.mp4", std::process::id()));
    let mut child = Command::new("ffmpeg")
        .args([
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
        ])
        .arg(format!("{width}x{height}"))
        .arg("-r")
        .arg(format!("{fps}"))
        .args([
            "-i",
            "-",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
        ])
        .arg(&temporary)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| failure(format!("cannot start ffmpeg ({e}); is it installed?")))?;
    let mut written = Ok(());
    if let Some(mut stdin) = child.stdin.take() {
        for frame in frames {
            let mut canvas = RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
            image::imageops::replace(&mut canvas, &frame, 0, 0);
            if let Err(e) = stdin.write_all(canvas.as_raw()) {
                written = Err(failure(format!("writing frames: {e}")));
                break;
            }
        }
    }
    let output = child
        .wait_with_output()
        .map_err(|e| failure(format!("waiting for ffmpeg: {e}")))?;
    if !output.status.success() {
        let _ = std::fs::remove_file(&temporary);
        return Err(failure(
            String::from_utf8_lossy(&output.stderr).trim().to_string(),
        ));
    }
    written?;
    std::fs::rename(&temporary, path).map_err(|source| ReportPageError::Io {
        path: path.to_path_buf(),
        source,
    })
}
