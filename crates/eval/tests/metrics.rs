//! The error measures on hand-built cases with known answers and against numpy / scipy
//! reference values (tools/gen_eval_fixtures.py).

use approx::assert_relative_eq;
use eval::metrics::{frame_errors, score};
use geometry::nalgebra::{Point3, Rotation3, Vector3};
use proptest::prelude::*;
use serde::Deserialize;

fn pose() -> Vec<Point3<f64>> {
    vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(10.0, 1.0, -2.0),
        Point3::new(-3.0, 8.0, 4.0),
        Point3::new(2.0, -5.0, 9.0),
        Point3::new(7.0, 6.0, 1.0),
    ]
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_similarity_of_the_truth_has_zero_pmpjpe_and_the_expected_mpjpe() {
    let truth = pose();
    let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let scale = 2.0;
    // Scaling by 2 about the centroid then rotating: each joint moves by a known amount.
    let centroid = truth.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / truth.len() as f64;
    let prediction: Vec<Point3<f64>> = truth
        .iter()
        .map(|p| Point3::from(centroid + scale * (rotation * (p.coords - centroid))))
        .collect();
    let errors = frame_errors(&prediction, &truth);
    for (e, (p, g)) in errors.iter().zip(prediction.iter().zip(&truth)) {
        assert!(e.pmpjpe < 1e-9, "PMPJPE {}", e.pmpjpe);
        assert_relative_eq!(e.mpjpe, (p - g).norm(), epsilon = 1e-12);
        // Same centroid: the mean shift is zero, so mean-shift MPJPE equals MPJPE.
        assert_relative_eq!(e.mean_shift_mpjpe, e.mpjpe, epsilon = 1e-9);
    }
    // For a quarter turn about z and scale 2: |2 R d - d|^2 = 5 |d_xy|^2 + |d_z|^2.
    for (e, g) in errors.iter().zip(&truth) {
        let d = g.coords - centroid;
        let expected = (5.0 * (d.x * d.x + d.y * d.y) + d.z * d.z).sqrt();
        assert_relative_eq!(e.mpjpe, expected, epsilon = 1e-9);
    }
}

#[test]
fn a_pure_translation_has_zero_mean_shift_error() {
    let truth = pose();
    let shift = Vector3::new(30.0, -40.0, 0.0);
    let prediction: Vec<_> = truth.iter().map(|p| p + shift).collect();
    for e in frame_errors(&prediction, &truth) {
        assert_relative_eq!(e.mpjpe, 50.0, epsilon = 1e-12);
        assert!(e.mean_shift_mpjpe < 1e-12);
        assert!(e.pmpjpe < 1e-9);
        assert!(e.n_mpjpe < 1e-12);
    }
}

#[test]
fn a_pure_scale_has_zero_n_mpjpe_but_not_zero_mean_shift_error() {
    let truth = pose();
    let prediction: Vec<_> = truth.iter().map(|p| Point3::from(p.coords * 0.5)).collect();
    let errors = frame_errors(&prediction, &truth);
    assert!(errors.iter().all(|e| e.n_mpjpe < 1e-12 && e.pmpjpe < 1e-9));
    assert!(errors.iter().any(|e| e.mean_shift_mpjpe > 1.0));
}

#[test]
fn a_reflection_does_not_help_pmpjpe() {
    let truth = pose();
    let mirrored: Vec<_> = truth.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
    let errors = frame_errors(&mirrored, &truth);
    // A reflection would align the mirror image exactly; a proper rotation cannot.
    let pmpjpe = mean(errors.iter().map(|e| e.pmpjpe));
    assert!(pmpjpe > 1.0, "PMPJPE {pmpjpe}");
    // The identity is a candidate alignment: never above the mean-shift MPJPE.
    assert!(pmpjpe <= mean(errors.iter().map(|e| e.mean_shift_mpjpe)) + 1e-9);
}

#[test]
fn coincident_predictions_score_the_spread_of_the_truth() {
    let truth = pose();
    let prediction = vec![Point3::new(1.0, 2.0, 3.0); truth.len()];
    let centroid = truth.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / truth.len() as f64;
    for (e, g) in frame_errors(&prediction, &truth).iter().zip(&truth) {
        let spread = (g.coords - centroid).norm();
        assert_relative_eq!(e.pmpjpe, spread, epsilon = 1e-12);
        assert_relative_eq!(e.n_mpjpe, spread, epsilon = 1e-12);
        assert_relative_eq!(e.mean_shift_mpjpe, spread, epsilon = 1e-12);
    }
}

#[derive(Deserialize)]
struct Case {
    kind: String,
    prediction: Vec<[f64; 3]>,
    truth: Vec<[f64; 3]>,
    mpjpe: Vec<f64>,
    mean_shift_mpjpe: Vec<f64>,
    pmpjpe: Vec<f64>,
    n_mpjpe: Vec<f64>,
    pmpjpe_reflection_allowed: Vec<f64>,
}

fn cases() -> Vec<Case> {
    let text = include_str!("fixtures/metrics_cases.json");
    serde_json::from_str(text).expect("fixture parses")
}

#[test]
fn per_joint_errors_match_numpy_and_scipy() {
    for case in cases() {
        let p: Vec<_> = case.prediction.iter().map(|&v| Point3::from(v)).collect();
        let g: Vec<_> = case.truth.iter().map(|&v| Point3::from(v)).collect();
        let errors = frame_errors(&p, &g);
        for (j, e) in errors.iter().enumerate() {
            assert_relative_eq!(e.mpjpe, case.mpjpe[j], max_relative = 1e-10);
            assert_relative_eq!(
                e.mean_shift_mpjpe,
                case.mean_shift_mpjpe[j],
                max_relative = 1e-10
            );
            assert_relative_eq!(
                e.pmpjpe,
                case.pmpjpe[j],
                max_relative = 1e-7,
                epsilon = 1e-9
            );
            assert_relative_eq!(e.n_mpjpe, case.n_mpjpe[j], max_relative = 1e-10);
        }
        if case.kind == "mirrored" {
            let ours = mean(errors.iter().map(|e| e.pmpjpe));
            let with_reflection = mean(case.pmpjpe_reflection_allowed.iter().copied());
            assert!(ours > 2.0 * with_reflection, "{ours} vs {with_reflection}");
        }
    }
}

#[test]
fn score_averages_frames_per_joint() {
    let cases = cases();
    let joints = cases[0].truth.len();
    let prediction: Vec<[f64; 3]> = cases.iter().flat_map(|c| c.prediction.clone()).collect();
    let truth: Vec<[f64; 3]> = cases.iter().flat_map(|c| c.truth.clone()).collect();
    let table = score(&prediction, &truth, joints);
    assert_eq!(table.frames, cases.len());
    for j in 0..joints {
        let expected = mean(cases.iter().map(|c| c.pmpjpe[j]));
        assert_relative_eq!(table.per_joint[j].pmpjpe, expected, max_relative = 1e-7);
    }
    let expected = mean(cases.iter().flat_map(|c| c.mpjpe.clone()));
    assert_relative_eq!(table.mean.mpjpe, expected, max_relative = 1e-12);
}

proptest! {
    #[test]
    fn any_similarity_of_the_truth_has_zero_pmpjpe(
        angles in prop::array::uniform3(-3.0f64..3.0),
        scale in 0.1f64..10.0,
        shift in prop::array::uniform3(-100.0f64..100.0),
    ) {
        let truth = pose();
        let rotation = Rotation3::from_euler_angles(angles[0], angles[1], angles[2]);
        let prediction: Vec<_> = truth
            .iter()
            .map(|p| Point3::from(scale * (rotation * p.coords) + Vector3::from(shift)))
            .collect();
        // The errors are measured from prediction onto truth: the inverse map must be found.
        for e in frame_errors(&prediction, &truth) {
            prop_assert!(e.pmpjpe < 1e-8);
        }
    }
}
