//! The exact Euclidean distance from every pixel of a mask to its nearest foreground pixel
//! (Felzenszwalb and Huttenlocher's two-pass lower envelope of parabolas, linear in the
//! number of pixels).

use super::morphology::Mask;

impl Mask {
    /// Per pixel (row-major), the Euclidean distance in pixels from its centre to the centre
    /// of the nearest foreground pixel: 0 on the foreground, `f32::INFINITY` everywhere when
    /// the mask is empty.
    pub fn distances(&self) -> Vec<f32> {
        let (w, h) = (self.width, self.height);
        if self.count() == 0 {
            return vec![f32::INFINITY; w * h];
        }
        let far = ((w * w + h * h) as f64) * 4.0 + 1.0;
        let mut squared: Vec<f64> = self
            .data
            .iter()
            .map(|&v| if v != 0 { 0.0 } else { far })
            .collect();
        let mut line = Vec::with_capacity(w.max(h));
        for x in 0..w {
            line.clear();
            line.extend((0..h).map(|y| squared[y * w + x]));
            for (y, value) in squared_distances_1d(&line).into_iter().enumerate() {
                squared[y * w + x] = value;
            }
        }
        for y in 0..h {
            let row = &mut squared[y * w..(y + 1) * w];
            let done = squared_distances_1d(row);
            row.copy_from_slice(&done);
        }
        squared.into_iter().map(|d| d.sqrt() as f32).collect()
    }
}

/// `out[q] = min_p (q - p)^2 + f[p]`: the lower envelope of the parabolas rooted at each
/// sample of `f`.
fn squared_distances_1d(f: &[f64]) -> Vec<f64> {
    let n = f.len();
    let mut roots = vec![0usize; n];
    let mut bounds = vec![0f64; n + 1];
    let mut k = 0usize;
    bounds[0] = f64::NEG_INFINITY;
    bounds[1] = f64::INFINITY;
    let meet = |q: usize, p: usize| {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in 1..n {
        let mut s = meet(q, roots[k]);
        while s <= bounds[k] {
            k -= 1;
            s = meet(q, roots[k]);
        }
        k += 1;
        roots[k] = q;
        bounds[k] = s;
        bounds[k + 1] = f64::INFINITY;
    }
    let mut out = vec![0f64; n];
    k = 0;
    for (q, value) in out.iter_mut().enumerate() {
        while bounds[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - roots[k] as f64;
        *value = d * d + f[roots[k]];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_force(mask: &Mask) -> Vec<f32> {
        let on: Vec<(f64, f64)> = (0..mask.data.len())
            .filter(|&p| mask.data[p] != 0)
            .map(|p| ((p % mask.width) as f64, (p / mask.width) as f64))
            .collect();
        (0..mask.data.len())
            .map(|p| {
                let (x, y) = ((p % mask.width) as f64, (p / mask.width) as f64);
                on.iter()
                    .map(|&(u, v)| ((x - u).powi(2) + (y - v).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min) as f32
            })
            .collect()
    }

    #[test]
    fn one_pixel_gives_the_distance_to_it() {
        let mut data = vec![0; 7 * 5];
        data[2 * 7 + 3] = 1;
        let d = Mask {
            width: 7,
            height: 5,
            data,
        }
        .distances();
        assert_eq!(d[2 * 7 + 3], 0.0);
        assert_eq!(d[2 * 7 + 6], 3.0);
        assert_eq!(d[0], (9.0f32 + 4.0).sqrt());
        assert_eq!(d[4 * 7 + 6], (9.0f32 + 4.0).sqrt());
    }

    #[test]
    fn an_empty_mask_is_infinitely_far() {
        let d = Mask {
            width: 3,
            height: 2,
            data: vec![0; 6],
        }
        .distances();
        assert!(d.iter().all(|v| v.is_infinite()));
    }

    proptest! {
        #[test]
        fn matches_the_brute_force_minimum(
            width in 1usize..12,
            height in 1usize..12,
            seed in proptest::collection::vec(0u8..10, 144),
        ) {
            let data: Vec<u8> = seed[..width * height].iter().map(|&v| u8::from(v == 0)).collect();
            let mask = Mask { width, height, data };
            let fast = mask.distances();
            let slow = brute_force(&mask);
            for (a, b) in fast.iter().zip(&slow) {
                prop_assert!(a == b || (a - b).abs() < 1e-5, "{a} != {b}");
            }
        }
    }
}
