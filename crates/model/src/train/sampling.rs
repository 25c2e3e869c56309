//! Training pairs (t, t+k), visited in a fresh permutation each epoch. The permutation of an epoch is a pure
//! function of (seed, epoch), so the batch of any step is known without replaying the run:
//! that makes resumed runs draw exactly the batches an uninterrupted run draws.

use data::rng::Rng;

/// One training pair: rows of frame t and frame t+k in the frame store, and the stored
/// session they belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair {
    /// Frame-store row of the frame set at t.
    pub first: i64,
    /// Frame-store row of the frame set at t + k.
    pub second: i64,
    /// Index of the session among the run's training sessions.
    pub session: usize,
    /// The session frame t that starts the pair.
    pub frame: usize,
}

/// Deterministic epoch-wise sampler of training pairs.
pub struct PairSampler {
    pairs: Vec<Pair>,
    seed: u64,
    batch_size: usize,
    /// The epoch whose permutation `order` holds.
    cached_epoch: Option<u64>,
    order: Vec<usize>,
}

impl PairSampler {
    /// The sampler of `pairs`, `batch_size` a step, shuffled per epoch from `seed`.
    pub fn new(pairs: Vec<Pair>, seed: u64, batch_size: usize) -> PairSampler {
        PairSampler {
            pairs,
            seed,
            batch_size,
            cached_epoch: None,
            order: Vec::new(),
        }
    }

    /// Every pair, in the order they were planned.
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// Number of distinct pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when no session is long enough for a pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Steps per epoch (an epoch is one pass over the pairs; at least 1).
    pub fn steps_per_epoch(&self) -> u64 {
        (self.pairs.len() / self.batch_size).max(1) as u64
    }

    /// The (fractional) epoch at the start of `step` (0-based).
    pub fn epoch_of(&self, step: u64) -> f64 {
        (step * self.batch_size as u64) as f64 / self.pairs.len().max(1) as f64
    }

    /// The batch of 0-based `step`: sample i = step * B + b is pair order(i / N)[i % N].
    pub fn batch(&mut self, step: u64) -> Vec<Pair> {
        let n = self.pairs.len() as u64;
        (0..self.batch_size as u64)
            .map(|b| {
                let i = step * self.batch_size as u64 + b;
                let index = self.order_of(i / n)[(i % n) as usize];
                self.pairs[index]
            })
            .collect()
    }

    fn order_of(&mut self, epoch: u64) -> &[usize] {
        if self.cached_epoch != Some(epoch) {
            let mut order: Vec<usize> = (0..self.pairs.len()).collect();
            Rng::new(self.seed).fork(epoch).shuffle(&mut order);
            self.order = order;
            self.cached_epoch = Some(epoch);
        }
        &self.order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sessions of 10 and 7 frames, pairs 3 frames apart; row = 100 session + frame.
    fn sampler(seed: u64, batch: usize) -> PairSampler {
        let pairs = [10usize, 7]
            .iter()
            .enumerate()
            .flat_map(|(s, &count)| (0..count - 3).map(move |t| (s, t)))
            .map(|(s, t)| Pair {
                first: (s * 100 + t) as i64,
                second: (s * 100 + t + 3) as i64,
                session: s,
                frame: t,
            })
            .collect();
        PairSampler::new(pairs, seed, batch)
    }

    #[test]
    fn an_epoch_visits_every_pair_once() {
        let mut s = sampler(5, 1);
        let mut seen: Vec<i64> = (0..11).map(|step| s.batch(step)[0].first).collect();
        seen.sort();
        let mut all: Vec<i64> = s.pairs.iter().map(|p| p.first).collect();
        all.sort();
        assert_eq!(seen, all);
    }

    #[test]
    fn batches_depend_only_on_seed_and_step() {
        let mut a = sampler(9, 3);
        let mut b = sampler(9, 3);
        let forward: Vec<Vec<Pair>> = (0..12).map(|step| a.batch(step)).collect();
        let backward: Vec<Vec<Pair>> = (0..12).rev().map(|step| b.batch(step)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        let mut c = sampler(10, 3);
        assert_ne!(
            forward[0..4].to_vec(),
            (0..4).map(|s| c.batch(s)).collect::<Vec<_>>()
        );
    }
}
