//! Connected components (8-connected) of a foreground mask, with the moments the localiser
//! needs: area, centroid, difference-weighted centroid, bounding box, border contact.

use super::morphology::Mask;

/// One 8-connected foreground component.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Pixels.
    pub area: usize,
    /// Sums of the pixel coordinates (column, row).
    pub sum: [f64; 2],
    /// Sum of the weights (the differences to the background) of its pixels.
    pub mass: f64,
    /// Weighted sums of the pixel coordinates.
    pub weighted_sum: [f64; 2],
    /// Inclusive pixel bounds `[min x, min y, max x, max y]`.
    pub bounds: [usize; 4],
    /// True when a pixel lies on the image's outer row or column.
    pub touches_border: bool,
}

impl Component {
    /// Unweighted centroid, pixel coordinates.
    pub fn centroid(&self) -> [f64; 2] {
        let n = self.area.max(1) as f64;
        [self.sum[0] / n, self.sum[1] / n]
    }
}

/// Every 8-connected component of `mask`, largest area first; `weights` (one per pixel, the
/// same length as the mask) weight the mass moments.
pub fn components(mask: &Mask, weights: &[u8]) -> Vec<Component> {
    label(mask, weights).1
}

/// The largest 8-connected component of `mask` as a mask of its own (the first found of
/// equal ones; an empty mask stays empty).
pub fn largest_component(mask: &Mask) -> Mask {
    let (labels, _) = label(mask, &[]);
    Mask {
        data: labels.iter().map(|&l| u8::from(l == 1)).collect(),
        ..mask.clone()
    }
}

/// The components of `mask` (largest area first) and a label per pixel: `0` off the mask,
/// `i + 1` on component `i` of the list.
pub fn label(mask: &Mask, weights: &[u8]) -> (Vec<u32>, Vec<Component>) {
    let (w, h) = (mask.width, mask.height);
    let mut labels = vec![0u32; w * h];
    let mut stack = Vec::new();
    let mut found = Vec::new();
    for start in 0..w * h {
        if mask.data[start] == 0 || labels[start] != 0 {
            continue;
        }
        let id = found.len() as u32 + 1;
        labels[start] = id;
        stack.push(start);
        let mut c = Component::empty();
        while let Some(p) = stack.pop() {
            let (x, y) = (p % w, p / w);
            c.add(x, y, f64::from(weights.get(p).copied().unwrap_or(1)));
            c.touches_border |= x == 0 || y == 0 || x + 1 == w || y + 1 == h;
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let q = ny * w + nx;
                    if mask.data[q] != 0 && labels[q] == 0 {
                        labels[q] = id;
                        stack.push(q);
                    }
                }
            }
        }
        found.push(c);
    }
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by(|&a, &b| found[b].area.cmp(&found[a].area).then(a.cmp(&b)));
    let mut rank = vec![0u32; found.len() + 1];
    for (new, &old) in order.iter().enumerate() {
        rank[old + 1] = new as u32 + 1;
    }
    for l in &mut labels {
        *l = rank[*l as usize];
    }
    let sorted = order.iter().map(|&i| found[i].clone()).collect();
    (labels, sorted)
}

impl Component {
    /// An empty component (no pixels).
    pub fn empty() -> Component {
        Component {
            area: 0,
            sum: [0.0; 2],
            mass: 0.0,
            weighted_sum: [0.0; 2],
            bounds: [usize::MAX, usize::MAX, 0, 0],
            touches_border: false,
        }
    }

    /// Adds pixel (`x`, `y`) of weight `weight` to the moments and bounds.
    pub fn add(&mut self, x: usize, y: usize, weight: f64) {
        self.area += 1;
        self.sum[0] += x as f64;
        self.sum[1] += y as f64;
        self.mass += weight;
        self.weighted_sum[0] += weight * x as f64;
        self.weighted_sum[1] += weight * y as f64;
        self.bounds = [
            self.bounds[0].min(x),
            self.bounds[1].min(y),
            self.bounds[2].max(x),
            self.bounds[3].max(y),
        ];
    }

    /// Centroid weighted by the pixels' weights (the unweighted one when they sum to 0).
    pub fn weighted_centroid(&self) -> [f64; 2] {
        if self.mass > 0.0 {
            [
                self.weighted_sum[0] / self.mass,
                self.weighted_sum[1] / self.mass,
            ]
        } else {
            self.centroid()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_neighbours_join_and_separate_blobs_stay_apart() {
        let (w, h) = (8, 6);
        let mut data = vec![0u8; w * h];
        for (x, y) in [
            (1, 1),
            (2, 2),
            (3, 3),
            (6, 0),
            (7, 0),
            (6, 1),
            (7, 1),
            (7, 5),
        ] {
            data[y * w + x] = 1;
        }
        let mask = Mask {
            width: w,
            height: h,
            data,
        };
        let (labels, found) = label(&mask, &vec![1; w * h]);
        assert_eq!(labels[0], 0);
        assert_eq!((labels[6], labels[9], labels[5 * w + 7]), (1, 2, 3));
        assert_eq!(
            found.iter().map(|c| c.area).collect::<Vec<_>>(),
            vec![4, 3, 1]
        );
        assert_eq!(found[0].centroid(), [6.5, 0.5]);
        assert!(found[0].touches_border);
        assert_eq!(found[1].bounds, [1, 1, 3, 3]);
        assert!(!found[1].touches_border);
        let largest = largest_component(&mask);
        assert_eq!(largest.count(), 4);
        assert!([6, 7, w + 6, w + 7].iter().all(|&p| largest.data[p] == 1));
        let empty = Mask {
            data: vec![0; w * h],
            ..mask
        };
        assert_eq!(largest_component(&empty), empty);
    }
}
