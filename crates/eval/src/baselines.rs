//! Reference rows that know where the subject is but not its pose: the mean training pose
//! placed at each test frame's true centroid (the centroid baseline), and the same pose in
//! the body frame turned to each test frame's true heading (the heading-aware baseline). A
//! model has learned pose only where it beats both.
//!
//! The heading is the turn about the vertical (world z, up in the synthetic benchmark and the
//! world frames of Rat7M and Human3.6M) that best aligns the body-frame mean pose with the
//! frame's true pose (least squares over every joint, a closed form): an oracle that knows
//! position and heading, and nothing of the pose beyond.

/// Iterations of the body-frame mean (each aligns every train pose to the current mean).
const TEMPLATE_ITERATIONS: usize = 4;

/// The mean of `pose`'s joints.
fn centroid(pose: &[[f64; 3]]) -> [f64; 3] {
    let n = pose.len() as f64;
    let mut c = [0.0; 3];
    for p in pose {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    c
}

/// `pose` minus its centroid, and the centroid.
fn centred(pose: &[[f64; 3]]) -> (Vec<[f64; 3]>, [f64; 3]) {
    let c = centroid(pose);
    (
        pose.iter()
            .map(|p| [p[0] - c[0], p[1] - c[1], p[2] - c[2]])
            .collect(),
        c,
    )
}

/// The turn about z that best maps the centred `from` onto the centred `to` (least squares):
/// `atan2(sum from x to, sum from . to)` in the horizontal plane.
pub fn best_yaw(from: &[[f64; 3]], to: &[[f64; 3]]) -> f64 {
    let (mut cross, mut dot) = (0.0, 0.0);
    for (a, b) in from.iter().zip(to) {
        cross += a[0] * b[1] - a[1] * b[0];
        dot += a[0] * b[0] + a[1] * b[1];
    }
    cross.atan2(dot)
}

/// `pose` turned by `yaw` about z.
fn turned(pose: &[[f64; 3]], yaw: f64) -> impl Iterator<Item = [f64; 3]> + '_ {
    let (s, c) = yaw.sin_cos();
    pose.iter()
        .map(move |p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
}

/// The mean train pose about its centroid, in world orientation, `[J]`.
fn world_mean(train: &[[f64; 3]], joints: usize) -> Vec<[f64; 3]> {
    let frames = (train.len() / joints) as f64;
    let mut template = vec![[0.0; 3]; joints];
    for pose in train.chunks_exact(joints) {
        let (pose, _) = centred(pose);
        for (t, p) in template.iter_mut().zip(&pose) {
            for k in 0..3 {
                t[k] += p[k] / frames;
            }
        }
    }
    template
}

/// The mean train pose in the body frame, `[J]`: every centred train pose turned about z onto
/// the current mean, averaged, repeated (the first frame starts it).
pub fn body_frame_mean(train: &[[f64; 3]], joints: usize) -> Vec<[f64; 3]> {
    let poses: Vec<Vec<[f64; 3]>> = train
        .chunks_exact(joints)
        .map(|pose| centred(pose).0)
        .collect();
    let Some(first) = poses.first() else {
        return vec![[0.0; 3]; joints];
    };
    let mut template = first.clone();
    for _ in 0..TEMPLATE_ITERATIONS {
        let mut next = vec![[0.0; 3]; joints];
        for pose in &poses {
            let yaw = best_yaw(pose, &template);
            for (n, p) in next.iter_mut().zip(turned(pose, yaw)) {
                for k in 0..3 {
                    n[k] += p[k] / poses.len() as f64;
                }
            }
        }
        template = next;
    }
    template
}

/// The centroid baseline: the mean train pose about its centroid, placed at each test frame's
/// true centroid. `train` `[N * J]`, `test` `[M * J]` -> `[M * J]`.
pub fn centroid_baseline(train: &[[f64; 3]], test: &[[f64; 3]], joints: usize) -> Vec<[f64; 3]> {
    let template = world_mean(train, joints);
    test.chunks_exact(joints)
        .flat_map(|pose| {
            let c = centroid(pose);
            template
                .iter()
                .map(move |t| [t[0] + c[0], t[1] + c[1], t[2] + c[2]])
        })
        .collect()
}

/// The heading-aware baseline: the body-frame mean train pose turned to each test frame's true
/// heading and placed at its true centroid. `train` `[N * J]`, `test` `[M * J]` -> `[M * J]`.
pub fn heading_baseline(train: &[[f64; 3]], test: &[[f64; 3]], joints: usize) -> Vec<[f64; 3]> {
    let template = body_frame_mean(train, joints);
    test.chunks_exact(joints)
        .flat_map(|pose| {
            let (centred_pose, c) = centred(pose);
            let yaw = best_yaw(&template, &centred_pose);
            turned(&template, yaw)
                .map(move |p| [p[0] + c[0], p[1] + c[1], p[2] + c[2]])
                .collect::<Vec<_>>()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const POSE: [[f64; 3]; 4] = [
        [2.0, 0.0, 1.0],
        [-1.0, 0.5, 0.0],
        [0.0, -1.0, 3.0],
        [-1.0, 0.5, -4.0],
    ];

    #[test]
    fn the_best_yaw_undoes_a_known_turn() {
        for yaw in [0.3, -2.0, 3.0] {
            let turned: Vec<[f64; 3]> = turned(&POSE, yaw).collect();
            assert!((best_yaw(&POSE, &turned) - yaw).abs() < 1e-12, "{yaw}");
        }
    }

    #[test]
    fn one_pose_at_any_heading_and_place_is_found_exactly_and_the_centroid_baseline_is_not() {
        // Train: the same pose at headings spread over the circle; test: it again elsewhere.
        let place = |yaw: f64, at: [f64; 3]| -> Vec<[f64; 3]> {
            turned(&POSE, yaw)
                .map(|p| [p[0] + at[0], p[1] + at[1], p[2] + at[2]])
                .collect()
        };
        let train: Vec<[f64; 3]> = (0..12)
            .flat_map(|i| place(i as f64 * 0.52, [i as f64, 2.0, 0.0]))
            .collect();
        let test = place(1.1, [40.0, -3.0, 5.0]);
        let heading = heading_baseline(&train, &test, 4);
        for (a, b) in heading.iter().zip(&test) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-9, "{a:?} {b:?}");
            }
        }
        let blob = centroid_baseline(&train, &test, 4);
        let error: f64 = blob
            .iter()
            .zip(&test)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .sum();
        assert!(
            error > 1.0,
            "the world-frame mean of turned poses is a blob: {error}"
        );
        let c = centroid(&test);
        let placed = centroid(&blob);
        for k in 0..3 {
            assert!((placed[k] - c[k]).abs() < 1e-9);
        }
    }
}
