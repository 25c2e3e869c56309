//! A least-recently-used cache of decoded frames with a bound on the bytes it holds, shared
//! by every view of a dataset (thread-safe, cheap to clone).

use image::RgbImage;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex, PoisonError};

/// Which frame: a video stream's id, the frame index and the decoded size.
pub type FrameKey = (u64, usize, [u32; 2]);

#[derive(Default)]
struct Lru {
    entries: HashMap<FrameKey, (RgbImage, u64)>,
    /// Last use -> key, oldest first.
    order: BTreeMap<u64, FrameKey>,
    clock: u64,
    bytes: usize,
}

/// Decoded frames, at most `budget` bytes of pixels; clones share the same frames.
#[derive(Clone)]
pub struct FrameCache {
    budget: usize,
    inner: Arc<Mutex<Lru>>,
}

impl FrameCache {
    /// An empty cache holding at most `budget` bytes of pixels (0 disables caching).
    pub fn new(budget: usize) -> FrameCache {
        FrameCache {
            budget,
            inner: Arc::new(Mutex::new(Lru::default())),
        }
    }

    /// The byte budget.
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// Bytes of pixels held now.
    pub fn bytes(&self) -> usize {
        self.lock().bytes
    }

    /// Number of frames held now.
    pub fn len(&self) -> usize {
        self.lock().entries.len()
    }

    /// True when nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A copy of the cached frame, marking it recently used.
    pub fn get(&self, key: &FrameKey) -> Option<RgbImage> {
        let mut lru = self.lock();
        lru.clock += 1;
        let clock = lru.clock;
        let (image, used) = lru.entries.get_mut(key)?;
        let old = std::mem::replace(used, clock);
        let image = image.clone();
        lru.order.remove(&old);
        lru.order.insert(clock, *key);
        Some(image)
    }

    /// Stores a frame, evicting the least recently used ones to stay within the budget; a
    /// frame larger than the whole budget is not stored.
    pub fn insert(&self, key: FrameKey, image: RgbImage) {
        let size = image.as_raw().len();
        if size > self.budget {
            return;
        }
        let mut lru = self.lock();
        if let Some((old, used)) = lru.entries.remove(&key) {
            lru.bytes -= old.as_raw().len();
            lru.order.remove(&used);
        }
        while lru.bytes + size > self.budget {
            let Some((_, oldest)) = lru.order.pop_first() else {
                break;
            };
            if let Some((evicted, _)) = lru.entries.remove(&oldest) {
                lru.bytes -= evicted.as_raw().len();
            }
        }
        lru.clock += 1;
        let clock = lru.clock;
        lru.order.insert(clock, key);
        lru.entries.insert(key, (image, clock));
        lru.bytes += size;
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Lru> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl std::fmt::Debug for FrameCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameCache")
            .field("budget", &self.budget)
            .field("bytes", &self.bytes())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(value: u8) -> RgbImage {
        RgbImage::from_pixel(4, 4, image::Rgb([value; 3]))
    }

    #[test]
    fn evicts_the_least_recently_used_frame_within_the_budget() {
        let cache = FrameCache::new(3 * 48);
        for i in 0..3u8 {
            cache.insert((0, i as usize, [4, 4]), frame(i));
        }
        assert_eq!(cache.get(&(0, 0, [4, 4])), Some(frame(0)));
        cache.insert((0, 3, [4, 4]), frame(3));
        assert_eq!(cache.len(), 3);
        assert_eq!(cache.bytes(), 3 * 48);
        assert!(
            cache.get(&(0, 1, [4, 4])).is_none(),
            "frame 1 was the oldest"
        );
        assert_eq!(cache.get(&(0, 0, [4, 4])), Some(frame(0)));
        assert_eq!(cache.get(&(0, 2, [4, 4])), Some(frame(2)));
        assert_eq!(cache.get(&(0, 3, [4, 4])), Some(frame(3)));
    }

    #[test]
    fn replacing_a_key_keeps_the_byte_count_and_a_zero_budget_stores_nothing() {
        let cache = FrameCache::new(100);
        cache.insert((1, 0, [4, 4]), frame(1));
        cache.insert((1, 0, [4, 4]), frame(2));
        assert_eq!((cache.len(), cache.bytes()), (1, 48));
        assert_eq!(cache.get(&(1, 0, [4, 4])), Some(frame(2)));
        let none = FrameCache::new(0);
        none.insert((1, 0, [4, 4]), frame(1));
        assert!(none.is_empty());
    }
}
