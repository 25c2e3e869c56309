//! Each realism effect of the default benchmark is there, deterministic, and off in the clean
//! benchmark: travel backwards and sideways, turns on the spot, rests and grooming; lighting
//! drift and sensor noise; tinted shadows; the subject's reflections in the walls; bedding
//! that the subject pushes; a hand that enters for a while.

use synth::motion::behaviour::Behaviour;
use synth::render::body::build_body;
use synth::render::{Appearance, Renderer};
use synth::{Generator, Realism, SynthConfig};

fn generator(realism: Realism, size: [u32; 2]) -> Generator {
    Generator::new(&SynthConfig {
        arena: Some(500.0),
        size,
        cameras: 2,
        realism,
        ..SynthConfig::default()
    })
    .unwrap()
}

/// Shares of the travelled distance (backwards, sideways) over every session, and the share of
/// frames whose root moves against the heading.
fn travel_shares(g: &Generator) -> (f64, f64, f64) {
    let (mut back, mut side, mut total, mut against, mut frames) = (0.0, 0.0, 0.0, 0, 0);
    for i in 0..g.config.sessions {
        let (_, motion) = g.session(i);
        for w in motion.signals.windows(2) {
            let d = [
                w[1].position[0] - w[0].position[0],
                w[1].position[1] - w[0].position[1],
            ];
            let length = d[0].hypot(d[1]);
            let along = d[0] * w[1].heading.cos() + d[1] * w[1].heading.sin();
            total += length;
            frames += 1;
            if along < -0.5 * length {
                back += length;
            } else if along.abs() <= 0.5 * length {
                side += length;
            }
            against += usize::from(along < -1e-6);
        }
    }
    (back / total, side / total, against as f64 / frames as f64)
}

#[test]
fn the_subject_backs_up_sidesteps_pivots_rests_and_grooms_and_the_clean_one_does_not() {
    let g = generator(Realism::default(), [32, 32]);
    let (back, side, against) = travel_shares(&g);
    println!("backwards {back:.3}, sideways {side:.3}, frames against the heading {against:.3}");
    let asked = &g.config.realism.motion;
    assert!((back - asked.backward).abs() < 0.08, "backwards {back}");
    assert!((side - asked.sideways).abs() < 0.06, "sideways {side}");
    assert!(against > 0.05, "{against}");
    let mut seen = std::collections::HashSet::new();
    let (mut pivoting, mut longest_still) = (0, 0.0f64);
    for i in 0..g.config.sessions {
        let (_, motion) = g.session(i);
        let mut still = 0;
        for s in &motion.signals {
            seen.insert(s.behaviour);
            pivoting += usize::from(s.turn.abs() > 0.5 && s.speed < 0.05);
            still = if s.speed < 0.02 && s.behaviour == Behaviour::Rest {
                still + 1
            } else {
                0
            };
            longest_still = longest_still.max(still as f64 / g.fps);
        }
    }
    for behaviour in [Behaviour::Pivot, Behaviour::Rest, Behaviour::Groom] {
        assert!(seen.contains(&behaviour), "no {behaviour:?}");
    }
    assert!(pivoting > 30, "turns on the spot in {pivoting} frames");
    assert!(longest_still >= 3.0, "longest rest {longest_still} s");

    let clean = generator(Realism::clean(), [32, 32]);
    let (back, side, against) = travel_shares(&clean);
    assert_eq!(
        (back, against),
        (0.0, 0.0),
        "the clean subject walks head first"
    );
    assert!(side < 0.01, "{side}");
}

/// Mean of one channel over a corner of the image (the lab floor beyond the arena, where
/// neither the subject nor a distractor goes).
fn corner_mean(image: &image::RgbImage, channel: usize) -> f64 {
    let pixels: Vec<f64> = (0..6)
        .flat_map(|y| (0..6).map(move |x| (x, y)))
        .map(|(x, y)| image.get_pixel(x, y).0[channel] as f64)
        .collect();
    pixels.iter().sum::<f64>() / pixels.len() as f64
}

#[test]
fn the_light_drifts_and_the_sensor_is_noisy_deterministically_and_not_in_the_clean_benchmark() {
    let g = generator(Realism::default(), [64, 64]);
    let recording = g.recording(0);
    let frames: Vec<_> = (0..g.frames)
        .step_by(150)
        .map(|t| g.render_frame(&recording, t))
        .collect();
    let means: Vec<f64> = frames
        .iter()
        .map(|views| corner_mean(&views[0], 1))
        .collect();
    let (low, high) = means.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &m| {
        (lo.min(m), hi.max(m))
    });
    assert!(high / low > 1.05, "the corner's brightness {means:?}");
    assert_eq!(
        g.render_frame(&recording, 10),
        g.render_frame(&recording, 10),
        "the noise is fixed by the seed"
    );
    // Two frames of a quiet corner differ pixel by pixel (noise), by about sqrt(2) noise.
    let (a, b) = (
        &g.render_frame(&recording, 20)[0],
        &g.render_frame(&recording, 21)[0],
    );
    let differences: Vec<f64> = (0..6)
        .flat_map(|y| (0..6).map(move |x| (x, y)))
        .map(|(x, y)| a.get_pixel(x, y).0[1] as f64 - b.get_pixel(x, y).0[1] as f64)
        .collect();
    let spread = (differences.iter().map(|d| d * d).sum::<f64>() / differences.len() as f64).sqrt();
    assert!(spread > 1.0, "frame-to-frame spread {spread}");

    let clean = generator(Realism::clean(), [64, 64]);
    let recording = clean.recording(0);
    let corners: Vec<f64> = (0..clean.frames)
        .step_by(150)
        .map(|t| corner_mean(&clean.render_frame(&recording, t)[0], 1))
        .collect();
    assert!(corners.windows(2).all(|w| w[0] == w[1]), "{corners:?}");
}

#[test]
fn tinted_shadows_dim_red_most_and_blue_least_and_grey_ones_alike() {
    let g = generator(Realism::clean(), [96, 96]);
    let (subject, motion) = g.session(0);
    let body = build_body(&g.skeleton, &subject, &motion.poses[30]);
    let dimming = |tint: f32| {
        let renderer = Renderer::with_appearance(
            &g.rig,
            &g.arena,
            &Appearance {
                reflections: 0.0,
                shadow_tint: tint,
            },
        );
        let mut ratios = [0.0f64; 3];
        let mut count = 0;
        for (index, view) in renderer.render_with_coverage(&body).iter().enumerate() {
            let background = renderer.background(index);
            for (i, (shaded, empty)) in view.image.pixels().zip(background.pixels()).enumerate() {
                let dark = (0..3).all(|k| (shaded.0[k] as f64) < 0.8 * empty.0[k] as f64);
                if view.coverage[i] == 0 && dark && empty.0.iter().all(|&c| c > 40) {
                    count += 1;
                    for (ratio, (s, e)) in ratios.iter_mut().zip(shaded.0.iter().zip(empty.0)) {
                        *ratio += *s as f64 / e as f64;
                    }
                }
            }
        }
        assert!(count > 5, "{count} shadow pixels");
        ratios.map(|r| r / count as f64)
    };
    let grey = dimming(0.0);
    assert!((grey[0] - grey[2]).abs() < 0.03, "grey shadows {grey:?}");
    let tinted = dimming(1.0);
    assert!(
        tinted[0] + 0.05 < tinted[1] && tinted[1] + 0.05 < tinted[2],
        "{tinted:?}"
    );
}

#[test]
fn the_walls_mirror_the_subject_outside_its_silhouette() {
    let g = generator(Realism::clean(), [96, 96]);
    let mirrored = Renderer::with_appearance(
        &g.rig,
        &g.arena,
        &Appearance {
            reflections: 0.3,
            shadow_tint: 0.0,
        },
    );
    let (subject, motion) = g.session(0);
    let mut changed = 0;
    for t in (0..g.frames).step_by(90) {
        let body = build_body(&g.skeleton, &subject, &motion.poses[t]);
        let plain = g.renderer.render_with_coverage(&body);
        let shown = mirrored.render_with_coverage(&body);
        for (a, b) in plain.iter().zip(&shown) {
            assert_eq!(a.coverage, b.coverage, "a reflection is not the subject");
            changed += a
                .image
                .pixels()
                .zip(b.image.pixels())
                .filter(|(p, q)| p != q)
                .count();
        }
    }
    assert!(changed > 20, "{changed} pixels show a reflection");
}

#[test]
fn bedding_is_pushed_about_and_a_hand_enters_and_leaves() {
    let g = generator(Realism::default(), [64, 64]);
    let recording = g.recording(0);
    let d = &recording.distractions;
    let (first, last) = (d.bedding(0), d.bedding(g.frames - 1));
    assert_eq!(first.len(), g.config.realism.distractors.bedding);
    let moved = first.iter().zip(&last).filter(|(a, b)| a != b).count();
    assert!(
        moved > 0 && moved < first.len(),
        "{moved} of {} patches moved",
        first.len()
    );
    let half = g.arena.half();
    assert!(last.iter().all(|p| p[0].abs() < half && p[1].abs() < half));
    let hand_frames = d.hand_frames();
    assert!(
        (30..=76).contains(&hand_frames),
        "{hand_frames} frames with a hand"
    );
    let t = (0..g.frames).find(|&t| d.hand_presence(t) == 1.0).unwrap();
    assert!(d.hand_presence(0) < 1.0 || d.hand_presence(g.frames - 1) < 1.0);
    // In a frame with the hand, pixels off the subject differ from the same frame without it.
    let body = build_body(&g.skeleton, &recording.subject, &recording.motion.poses[t]);
    let without = g.renderer.render_with_coverage(&body);
    let extras = d.primitives(t);
    let with = g.renderer.render_scene(&synth::render::FrameScene {
        body: &body,
        extras: &extras,
    });
    let changed: usize = without
        .iter()
        .zip(&with)
        .map(|(a, b)| {
            a.image
                .pixels()
                .zip(b.image.pixels())
                .filter(|(p, q)| p != q)
                .count()
        })
        .sum();
    assert!(
        changed > 200,
        "the hand and bedding change {changed} pixels"
    );
}
