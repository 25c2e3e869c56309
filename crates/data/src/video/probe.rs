//! What a video file holds, read once with `ffprobe`: display size, frame rate, codec, the
//! exact number of frames and the presentation time of every frame, which is what
//! frame-accurate seeking needs.

use crate::error::DataError;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The probed facts of one video's first video stream.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoInfo {
    /// The video file.
    pub path: PathBuf,
    /// Decoded frame size `[width, height]` as displayed (rotation metadata applied, as
    /// ffmpeg's decoder applies it).
    pub size: [u32; 2],
    /// Frames per second (average rate of the stream).
    pub fps: f64,
    /// Codec name as ffmpeg spells it (`h264`, `hevc`, `mpeg4`, ...).
    pub codec: String,
    /// Rotation metadata in degrees (0 for none).
    pub rotation: i32,
    /// Timestamp of frame `n` in stream time-base units, presentation order; `None` when
    /// packets carry no timestamps (then only decoding from the first frame is trusted).
    pts: Option<Vec<i64>>,
    /// Seconds per time-base unit.
    time_base: f64,
    /// Start time of the file, seconds (what `-ss` counts from).
    start_time: f64,
    frame_count: usize,
}

#[derive(Deserialize)]
struct Probe {
    #[serde(default)]
    packets: Vec<Packet>,
    #[serde(default)]
    streams: Vec<Stream>,
    format: Option<Format>,
}

#[derive(Deserialize)]
struct Packet {
    pts: Option<i64>,
    flags: Option<String>,
}

#[derive(Deserialize)]
struct Stream {
    codec_name: Option<String>,
    width: Option<u32>,
    height: Option<u32>,
    avg_frame_rate: Option<String>,
    r_frame_rate: Option<String>,
    time_base: Option<String>,
    nb_frames: Option<String>,
    #[serde(default)]
    side_data_list: Vec<SideData>,
    #[serde(default)]
    tags: std::collections::BTreeMap<String, String>,
}

#[derive(Deserialize)]
struct SideData {
    rotation: Option<f64>,
}

#[derive(Deserialize)]
struct Format {
    start_time: Option<String>,
}

/// Decodes every frame of `path`'s video stream on ffmpeg's fast path (no inverse transform,
/// no loop filter: every frame's bitstream is parsed, its pixels left unfinished) and returns
/// what the decoder reported (`Ok` when it reported nothing): a file damaged mid-way, which
/// probing passes, fails here as it would fail when training decodes it.
pub fn check_decodes(path: &Path) -> Result<(), String> {
    let output = Command::new("ffmpeg")
        .args([
            "-v",
            "error",
            "-nostdin",
            "-skip_loop_filter",
            "all",
            "-skip_idct",
            "all",
        ])
        .arg("-i")
        .arg(path)
        .args(["-map", "0:v:0", "-f", "null", "-"])
        .output()
        .map_err(|e| format!("cannot run ffmpeg ({e})"))?;
    let said = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = said.lines().filter(|l| !l.trim().is_empty()).collect();
    if output.status.success() && lines.is_empty() {
        return Ok(());
    }
    Err(format!(
        "decoding reports {} error line(s) ({}), the first: {}",
        lines.len(),
        output.status,
        lines.first().map_or("none", |l| l.trim())
    ))
}

/// Probes `path` with `ffprobe`: stream facts and one entry per packet (no decoding).
pub fn probe(path: &Path) -> Result<VideoInfo, DataError> {
    let fail = |message: String| DataError::Video {
        path: path.to_path_buf(),
        message,
    };
    if !path.is_file() {
        return Err(fail("no such file".into()));
    }
    let output = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-of", "json", "-show_entries"])
        .arg("stream=codec_name,width,height,avg_frame_rate,r_frame_rate,time_base,nb_frames:stream_side_data=rotation:stream_tags=rotate:packet=pts,flags:format=start_time")
        .arg(path)
        .output()
        .map_err(|source| DataError::ToolMissing {
            path: path.to_path_buf(),
            tool: "ffprobe",
            source,
        })?;
    if !output.status.success() {
        return Err(fail(format!(
            "ffprobe cannot read it: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let probe: Probe =
        serde_json::from_slice(&output.stdout).map_err(|source| DataError::ProbeOutput {
            path: path.to_path_buf(),
            source,
        })?;
    let stream = probe
        .streams
        .first()
        .ok_or_else(|| fail("has no video stream".into()))?;
    let (Some(width), Some(height)) = (stream.width, stream.height) else {
        return Err(fail("the video stream has no frame size".into()));
    };
    let rotation = stream_rotation(stream);
    let size = if rotation.rem_euclid(180) == 90 {
        [height, width]
    } else {
        [width, height]
    };
    let fps = [&stream.avg_frame_rate, &stream.r_frame_rate]
        .into_iter()
        .flatten()
        .filter_map(|r| parse_ratio(r))
        .find(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| fail("the video stream has no frame rate".into()))?;
    let declared = stream
        .nb_frames
        .as_deref()
        .and_then(|n| n.parse::<usize>().ok());
    if let Some(declared) = declared.filter(|&n| n > probe.packets.len()) {
        return Err(fail(format!(
            "truncated: the container declares {declared} frames, only {} can be read ({})",
            probe.packets.len(),
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let packets: Vec<&Packet> = probe
        .packets
        .iter()
        .filter(|p| !p.flags.as_deref().unwrap_or("").contains('D'))
        .collect();
    if packets.is_empty() {
        return Err(fail("has no video frames (empty or truncated)".into()));
    }
    let time_base = stream.time_base.as_deref().and_then(parse_ratio);
    let pts = time_base.and_then(|_| sorted_pts(&packets));
    let start = probe
        .format
        .and_then(|f| f.start_time)
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(0.0);
    Ok(VideoInfo {
        path: path.to_path_buf(),
        size,
        fps,
        codec: stream
            .codec_name
            .clone()
            .unwrap_or_else(|| "unknown".into()),
        rotation,
        pts,
        time_base: time_base.unwrap_or(0.0),
        start_time: start,
        frame_count: packets.len(),
    })
}

impl VideoInfo {
    /// Number of frames (one per video packet, as decoding yields them).
    pub fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// True when frames can be sought by timestamp (every packet has its own).
    pub fn seekable(&self) -> bool {
        self.pts.is_some()
    }

    /// How to start decoding at `frame`: an `-ss` position (seconds) at or before the
    /// previous frame, and the exact timestamp (time-base units) of `frame`, the first to
    /// keep. `None` for frame 0 or when the video has no timestamps (decode from the start).
    pub fn seek_point(&self, frame: usize) -> Option<(f64, i64)> {
        let pts = self.pts.as_ref()?;
        if frame == 0 || frame >= pts.len() {
            return None;
        }
        let before = pts[frame - 1] as f64 * self.time_base - self.start_time;
        Some((before.max(0.0), pts[frame]))
    }
}

/// Rotation in degrees from the display matrix side data or the legacy `rotate` tag.
fn stream_rotation(stream: &Stream) -> i32 {
    let side = stream.side_data_list.iter().find_map(|s| s.rotation);
    let tag = stream
        .tags
        .get("rotate")
        .and_then(|r| r.parse::<f64>().ok());
    side.or(tag).map_or(0, |r| r.round() as i32)
}

/// `"30000/1001"` or `"30"` as a number; `None` for `0/0` and garbage.
fn parse_ratio(text: &str) -> Option<f64> {
    let value = match text.split_once('/') {
        Some((n, d)) => n.trim().parse::<f64>().ok()? / d.trim().parse::<f64>().ok()?,
        None => text.trim().parse::<f64>().ok()?,
    };
    value.is_finite().then_some(value)
}

/// Packet timestamps in presentation order (packets come in decode order); `None` when a
/// packet has none or two share one.
fn sorted_pts(packets: &[&Packet]) -> Option<Vec<i64>> {
    let mut pts: Vec<i64> = packets.iter().map(|p| p.pts).collect::<Option<_>>()?;
    pts.sort_unstable();
    pts.windows(2).all(|w| w[0] < w[1]).then_some(pts)
}

#[cfg(test)]
mod tests {
    use super::parse_ratio;

    #[test]
    fn ratios_parse_like_ffprobe_writes_them() {
        assert_eq!(parse_ratio("30/1"), Some(30.0));
        assert!((parse_ratio("30000/1001").unwrap() - 29.970_029_97).abs() < 1e-6);
        assert_eq!(parse_ratio("25"), Some(25.0));
        assert_eq!(parse_ratio("0/0"), None);
        assert_eq!(parse_ratio("x"), None);
    }
}
