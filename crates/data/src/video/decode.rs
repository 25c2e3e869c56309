//! Decoding through the `ffmpeg` binary: one process per read position, piping raw `rgb24`
//! frames in presentation order, optionally resized by ffmpeg's scaler. Starting at frame N
//! seeks the demuxer to the key frame at or before frame N-1 (`-noaccurate_seek -ss`), keeps
//! the original timestamps (`-copyts`) and drops every frame whose timestamp is below frame
//! N's probed one (`select`): exact integer comparison, whatever the container's seeking
//! and trimming conventions (accurate `-ss` trimming is off by one frame on AVI). Videos
//! without timestamps are decoded from the start and the first N frames skipped.

use crate::error::DataError;
use crate::video::probe::VideoInfo;
use image::RgbImage;
use std::io::{ErrorKind, Read};
use std::path::PathBuf;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::thread::JoinHandle;

/// Decoder threads per ffmpeg process: sessions keep one process per view open, so each
/// stays small (views are decoded in parallel instead).
const DECODER_THREADS: &str = "2";

/// Reads the frames of one video in order from frame `start` to the end.
pub struct FrameReader {
    child: Child,
    stdout: ChildStdout,
    stderr: Option<JoinHandle<String>>,
    path: PathBuf,
    size: [u32; 2],
    next: usize,
    frame_count: usize,
}

impl FrameReader {
    /// Starts decoding `info`'s video at frame `start`; frames come out `size` (`None`: the
    /// video's own size).
    pub fn open(
        info: &VideoInfo,
        start: usize,
        size: Option<[u32; 2]>,
    ) -> Result<FrameReader, DataError> {
        let fail = |message: String| DataError::Video {
            path: info.path.clone(),
            message,
        };
        if start >= info.frame_count() {
            return Err(fail(format!(
                "no frame {start}: the video has {} frames",
                info.frame_count()
            )));
        }
        let out_size = size.unwrap_or(info.size);
        if out_size[0] == 0 || out_size[1] == 0 {
            return Err(fail(format!(
                "cannot decode to {}x{}",
                out_size[0], out_size[1]
            )));
        }
        let seek = info.seek_point(start);
        let mut filters = Vec::new();
        let mut command = Command::new("ffmpeg");
        command.args(["-hide_banner", "-loglevel", "error", "-nostdin"]);
        if let Some((seconds, first_pts)) = seek {
            command.args([
                "-noaccurate_seek",
                "-ss",
                &format!("{seconds:.6}"),
                "-copyts",
            ]);
            filters.push(format!("select=gte(pts\\,{first_pts})"));
        }
        command.args(["-threads", DECODER_THREADS]);
        command.arg("-i").arg(&info.path);
        command.args(["-map", "0:v:0", "-an", "-sn", "-fps_mode", "passthrough"]);
        if out_size != info.size {
            filters.push(format!("scale={}:{}:flags=area", out_size[0], out_size[1]));
        }
        if !filters.is_empty() {
            command.args(["-vf", &filters.join(",")]);
        }
        command.args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"]);
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| DataError::ToolMissing {
                path: info.path.clone(),
                tool: "ffmpeg",
                source,
            })?;
        let (Some(stdout), Some(mut stderr)) = (child.stdout.take(), child.stderr.take()) else {
            return Err(fail("ffmpeg started without output pipes".into()));
        };
        let stderr = std::thread::spawn(move || {
            let mut text = String::new();
            let _ = stderr.read_to_string(&mut text);
            text
        });
        let mut reader = FrameReader {
            child,
            stdout,
            stderr: Some(stderr),
            path: info.path.clone(),
            size: out_size,
            next: if seek.is_some() { start } else { 0 },
            frame_count: info.frame_count(),
        };
        while reader.next < start {
            reader.read_next()?;
        }
        Ok(reader)
    }

    /// Index of the frame the next read returns.
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// Size `[width, height]` of the frames read.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// The next frame, `None` after the last one; an error when ffmpeg stops early (a
    /// truncated or corrupt file) or yields more frames than the probe counted.
    pub fn read_next(&mut self) -> Result<Option<RgbImage>, DataError> {
        let bytes = self.size[0] as usize * self.size[1] as usize * 3;
        let mut buffer = vec![0u8; bytes];
        let filled =
            read_full(&mut self.stdout, &mut buffer).map_err(|source| DataError::VideoIo {
                path: self.path.clone(),
                what: "reading decoded frames",
                source,
            })?;
        if filled == bytes && self.next >= self.frame_count {
            return Err(self.failure(format!(
                "decodes to more frames than the {} its packets count",
                self.frame_count
            )));
        }
        if filled < bytes {
            if filled == 0 && self.next == self.frame_count {
                self.finish()?;
                return Ok(None);
            }
            let message = format!(
                "decoding stopped at frame {} of {} (truncated or corrupt file?)",
                self.next, self.frame_count
            );
            return Err(self.failure(message));
        }
        self.next += 1;
        RgbImage::from_raw(self.size[0], self.size[1], buffer)
            .map(Some)
            .ok_or_else(|| self.failure("frame buffer of the wrong size".into()))
    }

    /// Waits for ffmpeg after the last frame and reports a failing exit.
    fn finish(&mut self) -> Result<(), DataError> {
        let status = self.child.wait().map_err(|source| DataError::VideoIo {
            path: self.path.clone(),
            what: "waiting for ffmpeg",
            source,
        })?;
        if status.success() {
            Ok(())
        } else {
            Err(self.failure(format!("ffmpeg exited with {status}")))
        }
    }

    /// An error carrying what ffmpeg said (stops the process first).
    fn failure(&mut self, message: String) -> DataError {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let said = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        let said = said.trim();
        DataError::Video {
            path: self.path.clone(),
            message: if said.is_empty() {
                message
            } else {
                format!("{message}; ffmpeg: {said}")
            },
        }
    }
}

impl Iterator for FrameReader {
    type Item = Result<RgbImage, DataError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.read_next().transpose()
    }
}

impl Drop for FrameReader {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// Frames `start .. start + count` of `info`'s video, `size` as in [`FrameReader::open`].
pub fn decode_range(
    info: &VideoInfo,
    start: usize,
    count: usize,
    size: Option<[u32; 2]>,
) -> Result<Vec<RgbImage>, DataError> {
    let mut reader = FrameReader::open(info, start, size)?;
    let mut frames = Vec::with_capacity(count);
    while frames.len() < count {
        match reader.read_next()? {
            Some(frame) => frames.push(frame),
            None => {
                return Err(DataError::Video {
                    path: info.path.clone(),
                    message: format!(
                        "asked for frames {start}..{}, the video has {}",
                        start + count,
                        info.frame_count()
                    ),
                })
            }
        }
    }
    Ok(frames)
}

/// Fills `buffer` as far as the stream allows; the number of bytes read.
fn read_full(stream: &mut impl Read, buffer: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buffer.len() {
        match stream.read(&mut buffer[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}
