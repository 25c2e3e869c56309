//! Renderer throughput: multi-view frame sets per second (default rodent scene, 4 cameras,
//! 128x128), rendering only (no PNG encoding), and with PNG encoding to memory.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use synth::render::body::build_body;
use synth::{Generator, SynthConfig};

fn frame_sets(c: &mut Criterion) {
    let generator = Generator::new(&SynthConfig::default()).expect("default rodent scene");
    let (subject, motion) = generator.session(0);
    let bodies: Vec<_> = motion
        .poses
        .iter()
        .step_by(7)
        .map(|p| build_body(&generator.skeleton, &subject, p))
        .collect();
    let mut group = c.benchmark_group("rodent_4cams_128x128");
    group.throughput(Throughput::Elements(1));
    let mut next = 0;
    group.bench_function("render_frame_set", |b| {
        b.iter(|| {
            next = (next + 1) % bodies.len();
            black_box(generator.renderer.render(&bodies[next]))
        })
    });
    group.bench_function("render_and_encode_png", |b| {
        b.iter(|| {
            next = (next + 1) % bodies.len();
            for image in generator.renderer.render(&bodies[next]) {
                let mut bytes = std::io::Cursor::new(Vec::new());
                image
                    .write_to(&mut bytes, image::ImageFormat::Png)
                    .expect("PNG encoding");
                black_box(bytes);
            }
        })
    });
    group.finish();
}

criterion_group!(benches, frame_sets);
criterion_main!(benches);
