//! The Butterworth smoothing against SciPy's `butter` and `sosfiltfilt`
//! (fixtures: tools/gen_smooth_fixtures.py).

use serde::Deserialize;
use smooth::Smoothing;

#[derive(Deserialize)]
struct Case {
    fps: f64,
    cutoff_hz: f64,
    order: usize,
    track: Vec<f64>,
    filtered: Vec<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

#[test]
fn a_noisy_track_is_filtered_as_scipy_filters_it() {
    let text = include_str!("fixtures/butterworth.json");
    let fixture: Fixture = serde_json::from_str(text).unwrap();
    assert_eq!(fixture.cases.len(), 4);
    for case in &fixture.cases {
        let smoothing = Smoothing::Butterworth {
            cutoff_hz: case.cutoff_hz,
            order: case.order,
        };
        // The track as keypoint 1 of 2, on its y axis; keypoint 0 and the other axes hold a
        // constant, which stays.
        let mut positions: Vec<[f64; 3]> = case
            .track
            .iter()
            .flat_map(|&y| [[7.0; 3], [7.0, y, 7.0]])
            .collect();
        smoothing.apply(&mut positions, 2, case.fps).unwrap();
        let label = format!(
            "order {} at {} Hz, {} fps",
            case.order, case.cutoff_hz, case.fps
        );
        for (t, expected) in case.filtered.iter().enumerate() {
            let got = positions[2 * t + 1][1];
            assert!(
                (got - expected).abs() < 1e-7,
                "{label}, frame {t}: {got} vs {expected}"
            );
            for value in [
                positions[2 * t],
                [positions[2 * t + 1][0], 7.0, positions[2 * t + 1][2]],
            ] {
                assert!(
                    value.iter().all(|v| (v - 7.0).abs() < 1e-9),
                    "{label}: {value:?}"
                );
            }
        }
    }
}
