//! Renderer throughput: multi-view frame sets per second (rodent scene, 4 cameras, 128x128),
//! rendering only (no PNG encoding) for the default benchmark and the clean one, and the
//! default with PNG encoding to memory.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use synth::{Generator, Realism, SynthConfig};

fn frame_sets(c: &mut Criterion) {
    let mut group = c.benchmark_group("rodent_4cams_128x128");
    group.throughput(Throughput::Elements(1));
    for (name, realism) in [("default", Realism::default()), ("clean", Realism::clean())] {
        let config = SynthConfig {
            realism,
            ..SynthConfig::default()
        };
        let generator = Generator::new(&config).expect("rodent scene");
        let recording = generator.recording(0);
        let mut next = 0;
        group.bench_function(format!("render_frame_set_{name}"), |b| {
            b.iter(|| {
                next = (next + 7) % generator.frames;
                black_box(generator.render_frame(&recording, next))
            })
        });
        if name == "default" {
            group.bench_function("render_and_encode_png", |b| {
                b.iter(|| {
                    next = (next + 7) % generator.frames;
                    for image in generator.render_frame(&recording, next) {
                        let mut bytes = std::io::Cursor::new(Vec::new());
                        image
                            .write_to(&mut bytes, image::ImageFormat::Png)
                            .expect("PNG encoding");
                        black_box(bytes);
                    }
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frame_sets);
criterion_main!(benches);
