//! Fixture builders shared by the layout and video tests: frames, ffmpeg-encoded videos,
//! MATLAB v5 files.
#![allow(dead_code)]

pub mod matv5;

use data::video::{OddSize, VideoWriter};
use image::RgbImage;
use std::path::Path;
use std::process::Command;

/// `n` distinct frames: a gradient with a bright square moving 3 px per frame and a
/// per-frame level band, so that neighbouring frames differ clearly.
pub fn pattern_frames(n: usize, [w, h]: [u32; 2]) -> Vec<RgbImage> {
    (0..n)
        .map(|t| {
            let x0 = (3 * t as u32) % w.saturating_sub(8).max(1);
            let y0 = (2 * t as u32) % h.saturating_sub(8).max(1);
            RgbImage::from_fn(w, h, |x, y| {
                if (x0..x0 + 8).contains(&x) && (y0..y0 + 8).contains(&y) {
                    image::Rgb([250, 250, 40])
                } else if y < 4 {
                    image::Rgb([((t * 37) % 256) as u8, 0, 0])
                } else {
                    image::Rgb([(x * 255 / w) as u8, (y * 255 / h) as u8, 128])
                }
            })
        })
        .collect()
}

/// Encodes `frames` with the crate's writer (libx264, one key frame).
pub fn encode(path: &Path, frames: &[RgbImage], fps: f64) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let size = [frames[0].width(), frames[0].height()];
    let mut writer = VideoWriter::spawn(path, size, fps, OddSize::FullChroma).unwrap();
    for frame in frames {
        writer.push(frame).unwrap();
    }
    writer.finish().unwrap();
}

/// Re-encodes `input` with extra ffmpeg output arguments (codec, GOP, metadata...).
pub fn transcode(input: &Path, output: &Path, args: &[&str]) {
    let status = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-i"])
        .arg(input)
        .args(args)
        .arg(output)
        .status()
        .unwrap();
    assert!(status.success(), "ffmpeg {args:?} failed");
}

/// Mean absolute difference per channel value of two images of one size.
pub fn mean_abs_diff(a: &RgbImage, b: &RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| (*x as i64 - *y as i64).unsigned_abs())
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

/// A synthetic benchmark (3 cameras, 64x64, `frames` per session, 2 sessions) written to
/// `out` with PNG frames and/or videos.
pub fn synth(out: &Path, frames: usize, png: bool, video: bool) -> synth::Generator {
    let config = synth::SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(frames),
        cameras: 3,
        size: [64, 64],
        png,
        video,
        ..synth::SynthConfig::default()
    };
    let generator = synth::Generator::new(&config).unwrap();
    generator.write(out, false, &|_, _| {}).unwrap();
    generator
}
