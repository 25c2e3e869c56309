//! The generated motion looks like behaviour: it covers the arena, is smooth, respects the
//! joint limits and keeps the feet on the floor, in the clean benchmark and with the default
//! realism (which walks less: it rests, grooms and turns on the spot too).

use synth::{Generator, Realism, SynthConfig};

fn generator(preset: &str, realism: Realism) -> Generator {
    Generator::new(&SynthConfig {
        skeleton: preset.into(),
        size: [32, 32],
        realism,
        ..SynthConfig::default()
    })
    .unwrap()
}

/// (realism, least cells of the 3 x 3 grid a joint visits in a session, least share of
/// frames moving). Every joint visits every cell in the dataset as a whole.
fn benchmarks() -> [(Realism, usize, f64); 2] {
    [(Realism::clean(), 9, 0.3), (Realism::default(), 3, 0.12)]
}

#[test]
fn every_joint_visits_every_part_of_the_arena() {
    for (preset, (realism, cells, _)) in ["rodent", "human"]
        .into_iter()
        .flat_map(|p| benchmarks().map(|b| (p, b)))
    {
        let clean = realism.is_clean();
        let g = generator(preset, realism);
        // 3 x 3 cells over the roaming square (the arena for the rodent, the capture area of the room).
        let side = if preset == "rodent" {
            g.arena.side
        } else {
            g.arena.roam
        };
        let mut dataset_visits = vec![[false; 9]; g.skeleton.len()];
        for index in 0..g.config.sessions {
            let (_, motion) = g.session(index);
            for (j, in_dataset) in dataset_visits.iter_mut().enumerate() {
                let mut visited = [false; 9];
                for pose in &motion.poses {
                    let p = pose.positions[j];
                    let cell = |v: f64| ((v / side + 0.5) * 3.0).floor().clamp(0.0, 2.0) as usize;
                    visited[cell(p.y) * 3 + cell(p.x)] = true;
                    assert!(
                        p.x.abs() < g.arena.half() && p.y.abs() < g.arena.half(),
                        "{preset}: joint left the arena"
                    );
                }
                let missing: Vec<usize> = (0..9).filter(|&c| !visited[c]).collect();
                assert!(
                    9 - missing.len() >= cells,
                    "{preset} (clean: {clean}) session {index}: joint {} never in cells \
                     {missing:?}",
                    g.skeleton.joints[j].name
                );
                (0..9).for_each(|c| in_dataset[c] |= visited[c]);
            }
        }
        for (j, visited) in dataset_visits.iter().enumerate() {
            assert!(
                visited.iter().all(|&v| v),
                "{preset} (clean: {clean}): joint {} misses a cell in every session",
                g.skeleton.joints[j].name
            );
        }
    }
}

#[test]
fn motion_is_smooth_within_limits_and_on_the_floor() {
    // Largest joint acceleration allowed, world units / s^2 (rat paws in a trot reach ~2 g).
    for ((preset, max_acceleration), (realism, _, least_moving)) in
        [("rodent", 40_000.0), ("human", 40_000.0)]
            .into_iter()
            .flat_map(|p| benchmarks().map(|b| (p, b)))
    {
        let g = generator(preset, realism);
        let dt = 1.0 / g.fps;
        let (subject, motion) = g.session(0);
        let mut worst: f64 = 0.0;
        for w in motion.poses.windows(3) {
            for j in 0..g.skeleton.len() {
                let a = (w[2].positions[j] - 2.0 * w[1].positions[j] + w[0].positions[j]).norm()
                    / (dt * dt);
                worst = worst.max(a);
            }
        }
        assert!(
            worst < max_acceleration,
            "{preset}: joint acceleration {worst:.0}"
        );
        let mut worst_angle: f64 = 0.0;
        for w in motion.angles.windows(3) {
            let joints = w[0].iter().zip(&w[1]).zip(&w[2]);
            for ((a, b), c) in joints {
                for axis in 0..3 {
                    let second = c[axis] - 2.0 * b[axis] + a[axis];
                    worst_angle = worst_angle.max(second.abs() / (dt * dt));
                }
            }
        }
        assert!(
            worst_angle < 30_000.0,
            "{preset}: angular acceleration {worst_angle:.0} deg/s^2"
        );
        for frame in &motion.angles {
            for (angles, joint) in frame.iter().zip(&g.skeleton.joints) {
                for (a, [lo, hi]) in angles.iter().zip(joint.limits) {
                    assert!(
                        *a > lo && *a < hi,
                        "{preset}: {} angle {a} outside [{lo}, {hi}]",
                        joint.name
                    );
                }
            }
        }
        let contacts: Vec<usize> = (0..g.skeleton.len())
            .filter(|&j| g.skeleton.joints[j].contact)
            .collect();
        let softness = 0.03 * g.skeleton.joints[0].offset[2] * subject.length_scale[0];
        for pose in &motion.poses {
            let lowest = contacts
                .iter()
                .map(|&j| pose.positions[j].z - subject.part_radius(&g.skeleton, j))
                .fold(f64::INFINITY, f64::min);
            assert!(
                lowest >= -1e-9 && lowest <= softness * (contacts.len() as f64).ln() + 1e-9,
                "{preset}: feet at {lowest}"
            );
        }
        let moving = motion.signals.iter().filter(|s| s.speed > 0.3).count() as f64
            / motion.signals.len() as f64;
        let longest_stop = motion
            .signals
            .iter()
            .fold((0usize, 0usize), |(run, best), s| {
                let run = if s.speed < 0.05 { run + 1 } else { 0 };
                (run, best.max(run))
            });
        let rearing: usize = (0..g.config.sessions)
            .map(|i| {
                g.session(i)
                    .1
                    .signals
                    .iter()
                    .filter(|s| s.rear > 0.3)
                    .count()
            })
            .sum();
        assert!(moving > least_moving, "{preset}: moving {moving}");
        assert!(
            longest_stop.1 as f64 > 0.5 * g.fps,
            "{preset}: never pauses for half a second"
        );
        assert!(rearing > 0, "{preset}: never rears or reaches");
    }
}
