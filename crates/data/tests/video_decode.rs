//! Video decoding through ffmpeg: exact frame counts, random access equal to sequential
//! decoding for every frame (several codecs, GOP structures with B-frames, portrait and
//! rotated videos), resizing, the bounded cache, and clear errors for broken files.

mod common;

use common::{encode, mean_abs_diff, pattern_frames, transcode};
use data::video::{decode_range, probe, FrameCache, FrameReader, VideoStream};
use std::path::{Path, PathBuf};

const FRAMES: usize = 45;

/// The source clip (64x48, 30 fps, libx264 with one key frame) and variants: many key
/// frames with B-frames, MPEG-4 part 2, portrait, and rotation metadata.
fn videos(dir: &Path) -> Vec<PathBuf> {
    let source = dir.join("source.mp4");
    encode(&source, &pattern_frames(FRAMES, [64, 48]), 30.0);
    let gop = dir.join("gop.mp4");
    transcode(
        &source,
        &gop,
        &[
            "-c:v", "libx264", "-g", "7", "-bf", "3", "-pix_fmt", "yuv420p",
        ],
    );
    let mpeg4 = dir.join("mpeg4.avi");
    transcode(&source, &mpeg4, &["-c:v", "mpeg4", "-g", "10", "-q:v", "3"]);
    let portrait = dir.join("portrait.mp4");
    encode(&portrait, &pattern_frames(FRAMES, [48, 64]), 30.0);
    let rotated = dir.join("rotated.mp4");
    transcode(
        &gop,
        &rotated,
        &["-c", "copy", "-metadata:s:v:0", "rotate=90"],
    );
    vec![source, gop, mpeg4, portrait, rotated]
}

#[test]
fn random_access_equals_sequential_decoding_for_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    for path in videos(dir.path()) {
        let info = probe(&path).unwrap();
        assert_eq!(info.frame_count(), FRAMES, "{}", path.display());
        assert!((info.fps - 30.0).abs() < 1e-9);
        let sequential: Vec<_> = FrameReader::open(&info, 0, None)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(sequential.len(), FRAMES, "{}", path.display());
        for pair in sequential.windows(2) {
            assert!(pair[0] != pair[1], "neighbouring frames must differ");
        }
        for n in (0..FRAMES).rev() {
            let single = decode_range(&info, n, 1, None).unwrap();
            assert!(single[0] == sequential[n], "{} frame {n}", path.display());
        }
        let stream = VideoStream::open(std::slice::from_ref(&path)).unwrap();
        let cache = FrameCache::new(0);
        for n in [44, 3, 4, 40, 0, 17, 16, 30, 31, 2, 44, 1] {
            let frame = stream.frame(n, None, &cache).unwrap();
            assert!(frame == sequential[n], "{} frame {n}", path.display());
        }
    }
}

#[test]
fn probe_reports_codec_size_and_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let paths = videos(dir.path());
    let facts: Vec<_> = paths
        .iter()
        .map(|p| {
            let i = probe(p).unwrap();
            (i.codec, i.size, i.rotation.rem_euclid(180))
        })
        .collect();
    assert_eq!(facts[0], ("h264".into(), [64, 48], 0));
    assert_eq!(facts[2], ("mpeg4".into(), [64, 48], 0));
    assert_eq!(facts[3], ("h264".into(), [48, 64], 0));
    assert_eq!(facts[4], ("h264".into(), [48, 64], 90));
    let rotated = FrameReader::open(&probe(&paths[4]).unwrap(), 0, None)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!(
        rotated.dimensions(),
        (48, 64),
        "ffmpeg applies the rotation"
    );
}

#[test]
fn resized_decoding_matches_downscaled_full_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clip.mp4");
    encode(&path, &pattern_frames(20, [64, 48]), 30.0);
    let info = probe(&path).unwrap();
    let full = decode_range(&info, 5, 10, None).unwrap();
    let small = decode_range(&info, 5, 10, Some([32, 24])).unwrap();
    for (f, s) in full.iter().zip(&small) {
        assert_eq!(s.dimensions(), (32, 24));
        let reference = image::imageops::resize(f, 32, 24, image::imageops::FilterType::Triangle);
        assert!(mean_abs_diff(s, &reference) < 6.0);
    }
}

#[test]
fn the_cache_stays_within_its_budget_and_serves_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clip.mp4");
    encode(&path, &pattern_frames(30, [64, 48]), 30.0);
    let stream = VideoStream::open(&[path]).unwrap();
    let frame_bytes = 64 * 48 * 3;
    let cache = FrameCache::new(4 * frame_bytes);
    let mut first = Vec::new();
    for n in 0..30 {
        first.push(stream.frame(n, None, &cache).unwrap());
        assert!(cache.bytes() <= cache.budget());
    }
    assert_eq!(cache.len(), 4);
    for n in (0..30).rev() {
        assert!(
            stream.frame(n, None, &cache).unwrap() == first[n],
            "frame {n}"
        );
    }
}

#[test]
fn two_interleaved_positions_are_read_by_two_decoders_without_seeking() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clip.mp4");
    encode(&path, &pattern_frames(FRAMES, [64, 48]), 30.0);
    let info = probe(&path).unwrap();
    let sequential: Vec<_> = FrameReader::open(&info, 0, None)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    let stream = VideoStream::open(&[path]).unwrap();
    let cache = FrameCache::new(0);
    // A training pair's frames t and t + 12, as the frame store reads them.
    for t in 0..30 {
        for n in [t, t + 12] {
            assert!(
                stream.frame(n, None, &cache).unwrap() == sequential[n],
                "frame {n}"
            );
        }
    }
    assert_eq!(stream.decoders_opened(), 2);
}

#[test]
fn broken_videos_give_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.mp4");
    encode(&good, &pattern_frames(40, [64, 48]), 30.0);
    let bytes = std::fs::read(&good).unwrap();

    let garbage = dir.path().join("garbage.mp4");
    std::fs::write(&garbage, b"not a video at all").unwrap();
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    for path in [&garbage, &cut, &dir.path().join("missing.mp4")] {
        let error = probe(path).unwrap_err().to_string();
        assert!(error.contains(&*path.to_string_lossy()), "{error}");
    }

    // Index first (faststart), data cut: the container's frame count gives it away.
    let indexed = dir.path().join("indexed.mp4");
    transcode(&good, &indexed, &["-c", "copy", "-movflags", "+faststart"]);
    let bytes = std::fs::read(&indexed).unwrap();
    let truncated = dir.path().join("truncated.mp4");
    std::fs::write(&truncated, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let error = probe(&truncated).unwrap_err().to_string();
    assert!(
        error.contains("truncated.mp4") && error.contains("truncated:"),
        "{error}"
    );
    let info = probe(&indexed).unwrap();
    let error = decode_range(&info, 38, 5, None).unwrap_err().to_string();
    assert!(
        error.contains("indexed.mp4") && error.contains("38..43"),
        "{error}"
    );
}
