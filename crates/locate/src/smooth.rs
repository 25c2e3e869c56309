//! Temporal smoothing of the measured centres (a median filter against outliers, then a
//! short moving average against jitter) and linear gap filling over the whole session.

/// Per coordinate, the median of the `window` (odd) samples centred on each sample; near the
/// ends the window shrinks symmetrically (the first and last samples stay as they are).
pub fn median_filter(values: &[[f64; 3]], window: usize) -> Vec<[f64; 3]> {
    filter(values, window, |samples| {
        samples.sort_by(f64::total_cmp);
        samples[samples.len() / 2]
    })
}

/// Per coordinate, the mean of the `window` (odd) samples centred on each sample, the
/// window shrinking symmetrically near the ends.
pub fn moving_average(values: &[[f64; 3]], window: usize) -> Vec<[f64; 3]> {
    filter(values, window, |samples| {
        samples.iter().sum::<f64>() / samples.len() as f64
    })
}

/// A centred sliding-window filter: `reduce` gets the window's values of one coordinate.
fn filter(values: &[[f64; 3]], window: usize, reduce: impl Fn(&mut [f64]) -> f64) -> Vec<[f64; 3]> {
    let half = window / 2;
    let n = values.len();
    let mut samples = Vec::with_capacity(window);
    (0..n)
        .map(|i| {
            let reach = half.min(i).min(n - 1 - i);
            let mut out = [0.0; 3];
            for (axis, value) in out.iter_mut().enumerate() {
                samples.clear();
                samples.extend(values[i - reach..=i + reach].iter().map(|v| v[axis]));
                *value = reduce(&mut samples);
            }
            out
        })
        .collect()
}

/// The values at every frame `0..frame_count` from values known at the increasing frames
/// `known`: linear interpolation between known frames, the nearest known value held before
/// the first and after the last. Empty when nothing is known.
pub fn fill_gaps(known: &[usize], values: &[[f64; 3]], frame_count: usize) -> Vec<[f64; 3]> {
    if known.is_empty() || values.len() != known.len() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(frame_count);
    let mut next = 0;
    for t in 0..frame_count {
        while next < known.len() && known[next] < t {
            next += 1;
        }
        let value = if next == 0 {
            values[0]
        } else if next == known.len() {
            values[known.len() - 1]
        } else if known[next] == t {
            values[next]
        } else {
            let (t0, t1) = (known[next - 1], known[next]);
            let s = (t - t0) as f64 / (t1 - t0) as f64;
            let (a, b) = (values[next - 1], values[next]);
            [
                a[0] + s * (b[0] - a[0]),
                a[1] + s * (b[1] - a[1]),
                a[2] + s * (b[2] - a[2]),
            ]
        };
        out.push(value);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_removes_a_spike_and_keeps_a_ramp() {
        let mut values: Vec<[f64; 3]> = (0..9).map(|i| [i as f64, 0.0, 2.0 * i as f64]).collect();
        let ramp = values.clone();
        assert_eq!(median_filter(&values, 5), ramp);
        assert_eq!(moving_average(&values, 3), ramp);
        values[4][1] = 500.0;
        assert!(median_filter(&values, 5).iter().all(|v| v[1] == 0.0));
    }

    #[test]
    fn gaps_are_interpolated_and_ends_held() {
        let filled = fill_gaps(&[2, 6], &[[0.0, 0.0, 0.0], [4.0, 8.0, -4.0]], 9);
        assert_eq!(filled.len(), 9);
        assert_eq!(filled[0], [0.0, 0.0, 0.0]);
        assert_eq!(filled[2], [0.0, 0.0, 0.0]);
        assert_eq!(filled[3], [1.0, 2.0, -1.0]);
        assert_eq!(filled[6], [4.0, 8.0, -4.0]);
        assert_eq!(filled[8], [4.0, 8.0, -4.0]);
        assert!(fill_gaps(&[], &[], 5).is_empty());
    }
}
