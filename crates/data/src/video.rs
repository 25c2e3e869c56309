//! Video through the `ffmpeg` / `ffprobe` binaries: probing, frame-accurate decoding with a
//! frame cache, and the project's one MP4 writer.

pub mod cache;
pub mod decode;
pub mod probe;
pub mod stream;
pub mod writer;

pub use cache::FrameCache;
pub use decode::{decode_range, FrameReader};
pub use probe::{check_decodes, probe, VideoInfo};
pub use stream::VideoStream;
pub use writer::{encoded_bytes, OddSize, VideoWriter, QUALITY_CRF};

use std::process::{Command, Stdio};

/// True when an `ffmpeg` binary can be run.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}
