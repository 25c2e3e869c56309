//! Foreground thresholds from a histogram of background differences: the robust noise
//! level (median + k * MAD) and Otsu's threshold (see [`ThresholdMethod`] for the choice).

use super::options::ThresholdMethod;

/// A histogram of 8-bit differences.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// `counts[v]` = number of pixels whose difference is `v`.
    pub counts: [u64; 256],
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram { counts: [0; 256] }
    }
}

impl Histogram {
    /// Adds every value of `values`.
    pub fn add(&mut self, values: &[u8]) {
        for &v in values {
            self.counts[usize::from(v)] += 1;
        }
    }

    /// Number of values counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The lower median (0 for an empty histogram).
    pub fn median(&self) -> f64 {
        quantile_of(&self.counts, 0.5)
    }

    /// The median absolute deviation from the median.
    pub fn mad(&self) -> f64 {
        let median = self.median();
        let mut deviations = [0u64; 256];
        for (v, &count) in self.counts.iter().enumerate() {
            deviations[(v as f64 - median).abs().round() as usize] += count;
        }
        quantile_of(&deviations, 0.5)
    }

    /// Otsu's threshold: the `t` maximizing the between-class variance of `<= t` and `> t`
    /// (0 for a histogram with a single value).
    pub fn otsu(&self) -> f64 {
        let total = self.total() as f64;
        if total == 0.0 {
            return 0.0;
        }
        let sum_all: f64 = self
            .counts
            .iter()
            .enumerate()
            .map(|(v, &c)| v as f64 * c as f64)
            .sum();
        let (mut weight_low, mut sum_low) = (0.0, 0.0);
        let (mut best, mut best_t) = (-1.0, 0usize);
        for (t, &count) in self.counts.iter().enumerate().take(255) {
            weight_low += count as f64;
            sum_low += t as f64 * count as f64;
            let weight_high = total - weight_low;
            if weight_low == 0.0 || weight_high == 0.0 {
                continue;
            }
            let mean_low = sum_low / weight_low;
            let mean_high = (sum_all - sum_low) / weight_high;
            let between = weight_low * weight_high * (mean_low - mean_high).powi(2);
            if between > best {
                best = between;
                best_t = t;
            }
        }
        best_t as f64
    }

    /// The threshold `method` gives, floored at `min_threshold`: a pixel is foreground when
    /// its difference is strictly above it.
    pub fn threshold(&self, method: ThresholdMethod, min_threshold: f64) -> f64 {
        let raw = match method {
            ThresholdMethod::Noise { k } => self.median() + k * 1.4826 * self.mad(),
            ThresholdMethod::Otsu => self.otsu(),
        };
        raw.max(min_threshold)
    }
}

/// The smallest value whose cumulative count reaches `q` of the total.
fn quantile_of(counts: &[u64; 256], q: f64) -> f64 {
    let total: u64 = counts.iter().sum();
    if total == 0 {
        return 0.0;
    }
    let target = ((total as f64 * q).ceil() as u64).max(1);
    let mut cumulative = 0;
    for (v, &count) in counts.iter().enumerate() {
        cumulative += count;
        if cumulative >= target {
            return v as f64;
        }
    }
    255.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_statistics_ignore_a_small_bright_subject() {
        let mut histogram = Histogram::default();
        // Noise 0..=4 uniformly, 2 % of pixels at 80.
        for v in 0..=4u8 {
            histogram.add(&[v; 196]);
        }
        histogram.add(&[80u8; 20]);
        assert_eq!(histogram.median(), 2.0);
        assert_eq!(histogram.mad(), 1.0);
        let t = histogram.threshold(ThresholdMethod::Noise { k: 6.0 }, 0.0);
        assert!((t - (2.0 + 6.0 * 1.4826)).abs() < 1e-9);
        let otsu = histogram.otsu();
        assert!((4.0..80.0).contains(&otsu), "{otsu}");
    }

    #[test]
    fn the_floor_applies_to_a_noise_free_view() {
        let mut histogram = Histogram::default();
        histogram.add(&[0u8; 1000]);
        assert_eq!(
            histogram.threshold(ThresholdMethod::Noise { k: 6.0 }, 15.0),
            15.0
        );
        assert_eq!(histogram.threshold(ThresholdMethod::Otsu, 15.0), 15.0);
    }
}
