//! Video decoding throughput through ffmpeg, frames per second: sequential reading, reading
//! with resizing to 256x256, and random access (a seek per frame, no cache), on libx264
//! clips (GOP 60, B-frames) of moving noisy test patterns at 1328x1048 (Rat7M's size) and
//! 256x256.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use data::video::{probe, FrameCache, FrameReader, VideoInfo, VideoStream};
use std::hint::black_box;
use std::path::Path;
use std::process::Command;

const FRAMES: usize = 120;

fn clip(dir: &Path, [w, h]: [u32; 2]) -> VideoInfo {
    let path = dir.join(format!("{w}x{h}.mp4"));
    let source = format!("testsrc2=size={w}x{h}:rate=120,noise=alls=12:allf=t");
    let status = Command::new("ffmpeg")
        .args([
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            &source,
        ])
        .args([
            "-frames:v",
            &FRAMES.to_string(),
            "-c:v",
            "libx264",
            "-preset",
            "veryfast",
        ])
        .args(["-g", "60", "-bf", "2", "-pix_fmt", "yuv420p"])
        .arg(&path)
        .status()
        .expect("ffmpeg runs");
    assert!(status.success(), "encoding the benchmark clip");
    probe(&path).expect("probe the benchmark clip")
}

fn read_all(info: &VideoInfo, size: Option<[u32; 2]>) -> usize {
    let mut frames = 0;
    for frame in FrameReader::open(info, 0, size).expect("start decoding") {
        black_box(frame.expect("decode"));
        frames += 1;
    }
    frames
}

fn decoding(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temporary folder");
    for size in [[1328u32, 1048u32], [256, 256]] {
        let info = clip(dir.path(), size);
        let mut group = c.benchmark_group(format!("decode_{}x{}", size[0], size[1]));
        group.sample_size(10);
        group.throughput(Throughput::Elements(FRAMES as u64));
        group.bench_function("sequential", |b| b.iter(|| read_all(&info, None)));
        if size[0] > 256 {
            group.bench_function("sequential_resized_256", |b| {
                b.iter(|| read_all(&info, Some([256, 256])))
            });
        }
        let stream = VideoStream::from_chunks(vec![info.clone()]).expect("stream");
        let cache = FrameCache::new(0);
        let order: Vec<usize> = (0..16).map(|i| (i * 37 + 11) % FRAMES).collect();
        group.throughput(Throughput::Elements(order.len() as u64));
        group.bench_function("random_access", |b| {
            b.iter(|| {
                for &n in &order {
                    black_box(stream.frame(n, None, &cache).expect("frame"));
                }
            })
        });
        group.finish();
    }
}

criterion_group!(benches, decoding);
criterion_main!(benches);
