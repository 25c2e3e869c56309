//! The subject's size over a session (median of the per-frame sizes), the suggested side of
//! a subject-centred cube, and the box the centre moves in.

use super::options::LocateOptions;

/// The median of the finite values (the mean of the two middle ones for an even count);
/// `None` when there are none. Reorders `values`.
pub fn median(values: &mut [f64]) -> Option<f64> {
    // The linear-interpolation percentile 50 is exactly that.
    percentile(values, 50.0)
}

/// Linear-interpolation percentile `p` (0-100) of the finite values; `None` when there are
/// none. Reorders `values` (finite ones first, sorted).
pub fn percentile(values: &mut [f64], p: f64) -> Option<f64> {
    let mut n = 0;
    for i in 0..values.len() {
        if values[i].is_finite() {
            values.swap(n, i);
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let finite = &mut values[..n];
    finite.sort_by(f64::total_cmp);
    let position = (p.clamp(0.0, 100.0) / 100.0) * (n - 1) as f64;
    let (lo, hi) = (position.floor() as usize, position.ceil() as usize);
    let fraction = position - lo as f64;
    Some(finite[lo] + fraction * (finite[hi] - finite[lo]))
}

/// The subject's size over a session and the cube suggested for it.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeEstimate {
    /// Median of the per-frame sizes, world units.
    pub size: f64,
    /// The `options.size_percentile` percentile of the per-frame sizes.
    pub high: f64,
    /// `options.side_factor` x `high`: the side of a cube centred on the subject that holds
    /// its whole body (see [`LocateOptions::side_factor`]).
    pub suggested_side: f64,
}

/// The size estimate of the per-frame sizes `sizes` (frames without one left out); `None`
/// when no frame has a size.
pub fn estimate_size(sizes: &[f64], options: &LocateOptions) -> Option<SizeEstimate> {
    let mut values: Vec<f64> = sizes
        .iter()
        .copied()
        .filter(|s| s.is_finite() && *s > 0.0)
        .collect();
    let high = percentile(&mut values, options.size_percentile)?;
    let size = median(&mut values)?;
    Some(SizeEstimate {
        size,
        high,
        suggested_side: options.side_factor * high,
    })
}

/// The axis-aligned box `(min, max)` the points lie in; `None` for no finite point.
pub fn extent(points: &[[f64; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let finite = points.iter().filter(|p| p.iter().all(|v| v.is_finite()));
    finite.fold(None, |acc, p| {
        let (lo, hi) = acc.unwrap_or((*p, *p));
        Some((
            [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
            [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_percentiles_skip_non_finite_values() {
        assert_eq!(median(&mut [3.0, f64::NAN, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut [2.0, 2.0, 1.0, 5.0]), Some(2.0));
        assert_eq!(median(&mut [f64::NAN]), None);
        let mut v: Vec<f64> = (0..=100).map(f64::from).rev().collect();
        assert_eq!(percentile(&mut v, 95.0), Some(95.0));
        assert_eq!(percentile(&mut [1.0, 2.0], 50.0), Some(1.5));
    }

    #[test]
    fn the_suggested_side_is_the_factor_times_the_high_percentile() {
        let sizes: Vec<f64> = (1..=100).map(f64::from).collect();
        let e = estimate_size(&sizes, &LocateOptions::default()).unwrap();
        assert!((e.size - 50.5).abs() < 1e-9);
        assert!((e.high - 95.05).abs() < 1e-9);
        assert!((e.suggested_side - 1.75 * 95.05).abs() < 1e-9);
        assert_eq!(
            extent(&[[1.0, 5.0, 0.0], [-1.0, 6.0, f64::NAN], [0.0, 2.0, 3.0]]),
            Some(([0.0, 2.0, 0.0], [1.0, 5.0, 3.0]))
        );
    }
}
