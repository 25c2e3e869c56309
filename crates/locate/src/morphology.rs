//! Binary morphology on foreground masks: erosion, dilation and the opening that removes
//! speckle smaller than the structuring element (a square of side `2r + 1`).

/// A binary mask, row-major, `1` = foreground.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` values, 0 or 1.
    pub data: Vec<u8>,
}

impl Mask {
    /// Number of foreground pixels.
    pub fn count(&self) -> usize {
        self.data.iter().map(|&v| usize::from(v)).sum()
    }

    /// Erosion by a square of side `2r + 1` (the border is replicated, so a subject
    /// touching the image edge is not eaten from outside).
    pub fn eroded(&self, r: usize) -> Mask {
        self.filtered(r, u8::min)
    }

    /// Dilation by a square of side `2r + 1`.
    pub fn dilated(&self, r: usize) -> Mask {
        self.filtered(r, u8::max)
    }

    /// Opening: erosion then dilation; removes every foreground part that a
    /// `(2r + 1)^2` square does not fit in, and keeps the others' shape.
    pub fn opened(&self, r: usize) -> Mask {
        if r == 0 {
            return self.clone();
        }
        self.eroded(r).dilated(r)
    }

    /// Morphological reconstruction of `self` from `marker`: every pixel of `self` that an
    /// 8-connected path inside `self` joins to a pixel of `marker` (which must lie inside
    /// `self`). After an opening it restores the thin parts (a tail, a limb) of the blobs
    /// that survived, while speckle on its own stays removed.
    pub fn reconstructed_from(&self, marker: &Mask) -> Mask {
        let (w, h) = (self.width, self.height);
        let mut data = vec![0u8; w * h];
        let mut stack: Vec<usize> = (0..w * h)
            .filter(|&p| marker.data.get(p).is_some_and(|&m| m != 0) && self.data[p] != 0)
            .collect();
        for &p in &stack {
            data[p] = 1;
        }
        while let Some(p) = stack.pop() {
            let (x, y) = (p % w, p / w);
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let q = ny * w + nx;
                    if self.data[q] != 0 && data[q] == 0 {
                        data[q] = 1;
                        stack.push(q);
                    }
                }
            }
        }
        Mask {
            width: w,
            height: h,
            data,
        }
    }

    /// A separable square min or max filter.
    fn filtered(&self, r: usize, op: fn(u8, u8) -> u8) -> Mask {
        let (w, h) = (self.width, self.height);
        if r == 0 || w == 0 || h == 0 {
            return self.clone();
        }
        let mut rows = vec![0u8; w * h];
        for y in 0..h {
            let source = &self.data[y * w..(y + 1) * w];
            let target = &mut rows[y * w..(y + 1) * w];
            for (x, out) in target.iter_mut().enumerate() {
                let (lo, hi) = (x.saturating_sub(r), (x + r).min(w - 1));
                *out = source[lo..=hi].iter().copied().fold(source[x], op);
            }
        }
        let mut data = vec![0u8; w * h];
        for y in 0..h {
            let (lo, hi) = (y.saturating_sub(r), (y + r).min(h - 1));
            let target = &mut data[y * w..(y + 1) * w];
            target.copy_from_slice(&rows[y * w..(y + 1) * w]);
            for yy in lo..=hi {
                for (out, &v) in target.iter_mut().zip(&rows[yy * w..(yy + 1) * w]) {
                    *out = op(*out, v);
                }
            }
        }
        Mask {
            width: w,
            height: h,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(width: usize, height: usize, on: &[(usize, usize)]) -> Mask {
        let mut data = vec![0; width * height];
        for &(x, y) in on {
            data[y * width + x] = 1;
        }
        Mask {
            width,
            height,
            data,
        }
    }

    #[test]
    fn opening_removes_speckle_and_keeps_a_block() {
        let mut on: Vec<(usize, usize)> =
            (3..8).flat_map(|x| (2..6).map(move |y| (x, y))).collect();
        on.push((0, 9));
        on.push((9, 0));
        let m = mask(10, 10, &on);
        let opened = m.opened(1);
        assert_eq!(opened.count(), 20);
        assert_eq!(opened, mask(10, 10, &on[..20]));
    }

    #[test]
    fn reconstruction_restores_a_tail_but_not_speckle() {
        let mut on: Vec<(usize, usize)> =
            (3..8).flat_map(|x| (2..6).map(move |y| (x, y))).collect();
        on.extend([(8, 5), (9, 6), (9, 7), (0, 9)]);
        let m = mask(10, 10, &on);
        let restored = m.reconstructed_from(&m.opened(1));
        assert_eq!(restored, mask(10, 10, &on[..23]));
    }

    #[test]
    fn a_block_at_the_border_survives_the_opening() {
        let on: Vec<(usize, usize)> = (0..3).flat_map(|x| (0..3).map(move |y| (x, y))).collect();
        let m = mask(6, 6, &on);
        assert_eq!(m.opened(1), m);
    }
}
