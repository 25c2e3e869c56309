//! Frames a camera loses: a camera that drops out now and then (a loose cable, a full buffer)
//! records black frames in bursts. Only the first camera drops frames, so that a benchmark
//! can measure what one unreliable view costs.

use data::rng::Rng;

/// Shortest and longest burst of lost (or kept) frames, seconds.
const BURST_SECONDS: (f64, f64) = (0.2, 1.0);

/// For each of `frames` frames at `fps`, whether the first camera lost it: the session is cut
/// into bursts of 0.2-1 s, each lost with probability `share` (so about `share` of the frames
/// are lost; none when it is 0).
pub fn dropped_frames(share: f64, frames: usize, fps: f64, rng: &mut Rng) -> Vec<bool> {
    let mut dropped = Vec::with_capacity(frames);
    while dropped.len() < frames {
        let burst = (rng.range(BURST_SECONDS.0, BURST_SECONDS.1) * fps).round() as usize;
        let lost = rng.uniform() < share;
        let burst = burst.clamp(1, frames - dropped.len());
        dropped.extend(std::iter::repeat_n(lost, burst));
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn about_the_share_of_frames_is_lost_in_bursts() {
        let mut rng = Rng::new(7);
        let lost = dropped_frames(0.2, 60_000, 60.0, &mut rng);
        assert_eq!(lost.len(), 60_000);
        let share = lost.iter().filter(|&&l| l).count() as f64 / lost.len() as f64;
        assert!((share - 0.2).abs() < 0.02, "{share}");
        let bursts = lost.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(
            bursts < 60_000 / 12,
            "{bursts} changes: bursts, not single frames"
        );
        assert!(dropped_frames(0.0, 500, 60.0, &mut rng).iter().all(|&l| !l));
        assert_eq!(dropped_frames(0.5, 3, 60.0, &mut rng).len(), 3);
    }
}
