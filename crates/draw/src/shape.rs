//! Shapes at pixel coordinates (OpenCV convention: pixel `(u, v)` is centred on `[u, v]`):
//! [`disc`], [`ring`] and [`segment`], each in an [`Ink`]; one pixel ([`put`]); and the blend
//! of a colour into another ([`mix`]). Shapes that are not finite, or lie off the image, draw
//! nothing; the parts of a shape off the image are clipped.

use image::{Rgb, RgbImage};

/// How the edge of a shape meets the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    /// Anti-aliased: a pixel is covered fully whose centre lies half a pixel inside the
    /// shape, not at all half a pixel outside it, in proportion in between (the labelled
    /// videos).
    Smooth,
    /// The pixels whose centres lie inside the shape, fully; no others (the report page).
    Sharp,
    /// Segments traced at one sample per pixel of their longer axis, each sample setting its
    /// nearest pixel (width under 2) or the 2 x 2 pixels around it (width 2 or more): thin
    /// lines of even weight whatever their slope (the cube and track pictures, the synthetic
    /// contact sheet, whose bytes the benchmark's digests pin). Discs and rings draw as
    /// [`Edge::Sharp`].
    Stepped,
}

/// What a shape is drawn in: its colour, opacity and edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ink {
    /// The colour.
    pub colour: [u8; 3],
    /// Opacity in [0, 1] (above 1 counts as 1; 0 or below draws nothing).
    pub opacity: f64,
    /// How the edge is drawn.
    pub edge: Edge,
}

impl Ink {
    /// `colour`, opaque, with a sharp edge.
    pub fn sharp(colour: [u8; 3]) -> Ink {
        Ink {
            colour,
            opacity: 1.0,
            edge: Edge::Sharp,
        }
    }

    /// `colour` at `opacity`, anti-aliased.
    pub fn smooth(colour: [u8; 3], opacity: f64) -> Ink {
        Ink {
            colour,
            opacity,
            edge: Edge::Smooth,
        }
    }

    /// `colour`, opaque, stepped.
    pub fn stepped(colour: [u8; 3]) -> Ink {
        Ink {
            colour,
            opacity: 1.0,
            edge: Edge::Stepped,
        }
    }
}

/// A filled disc of `radius` pixels centred on `centre` (`[u, v]`).
pub fn disc(image: &mut RgbImage, centre: [f64; 2], radius: f64, ink: Ink) {
    fill(image, centre, centre, f64::NEG_INFINITY, radius, ink);
}

/// A ring: what lies between `radius - width` and `radius` pixels from `centre`.
pub fn ring(image: &mut RgbImage, centre: [f64; 2], radius: f64, width: f64, ink: Ink) {
    fill(image, centre, centre, radius - width, radius, ink);
}

/// A segment from `a` to `b`, `width` pixels wide: what lies within `width / 2` of it, or
/// its stepped trace ([`Edge::Stepped`]).
pub fn segment(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], width: f64, ink: Ink) {
    if ink.edge == Edge::Stepped {
        trace(image, a, b, width, ink);
    } else {
        fill(image, a, b, f64::NEG_INFINITY, width / 2.0, ink);
    }
}

/// Sets pixel `(x, y)` to `colour` when it lies inside the image.
pub fn put(image: &mut RgbImage, x: i64, y: i64, colour: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, Rgb(colour));
    }
}

/// `under` with `over` laid on it at `alpha` in [0, 1] (each channel rounded).
///
/// ```
/// assert_eq!(draw::mix([0, 0, 200], [200, 100, 0], 0.25), [50, 25, 150]);
/// ```
pub fn mix(under: [u8; 3], over: [u8; 3], alpha: f64) -> [u8; 3] {
    std::array::from_fn(|i| {
        (over[i] as f64 * alpha + under[i] as f64 * (1.0 - alpha))
            .round()
            .clamp(0.0, 255.0) as u8
    })
}

/// Blends `ink` into the pixels whose distance `d` to segment `a`-`b` lies in
/// `(inner, outer]` (sharp), or covers them in proportion to how far inside they lie
/// (smooth).
fn fill(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], inner: f64, outer: f64, ink: Ink) {
    if !(a.iter().chain(&b).all(|c| c.is_finite())
        && outer.is_finite()
        && !inner.is_nan()
        && ink.opacity > 0.0)
    {
        return;
    }
    let opacity = ink.opacity.min(1.0);
    let (w, h) = (image.width() as f64, image.height() as f64);
    let margin = outer + 0.5;
    let lo_u = (a[0].min(b[0]) - margin).floor().max(0.0);
    let hi_u = (a[0].max(b[0]) + margin).ceil().min(w - 1.0);
    let lo_v = (a[1].min(b[1]) - margin).floor().max(0.0);
    let hi_v = (a[1].max(b[1]) + margin).ceil().min(h - 1.0);
    if lo_u > hi_u || lo_v > hi_v {
        return;
    }
    for v in lo_v as u32..=hi_v as u32 {
        for u in lo_u as u32..=hi_u as u32 {
            let d = distance_to_segment([u as f64, v as f64], a, b);
            let coverage = match ink.edge {
                Edge::Smooth => {
                    (outer + 0.5 - d).clamp(0.0, 1.0) * (d - inner + 0.5).clamp(0.0, 1.0)
                }
                Edge::Sharp | Edge::Stepped => f64::from(u8::from(d <= outer && d > inner)),
            };
            if coverage > 0.0 {
                let pixel = image.get_pixel_mut(u, v);
                *pixel = Rgb(mix(pixel.0, ink.colour, coverage * opacity));
            }
        }
    }
}

/// The stepped trace of segment `a`-`b` (see [`Edge::Stepped`]); very long segments are
/// traced in at most 20,000 steps.
fn trace(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], width: f64, ink: Ink) {
    if !(a.iter().chain(&b).all(|c| c.is_finite()) && ink.opacity > 0.0) {
        return;
    }
    let span = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
    let steps = (span.ceil() as usize).clamp(1, 20_000);
    let wide = width >= 2.0;
    let offsets: &[(i64, i64)] = if wide {
        &[(0, 0), (1, 0), (0, 1), (1, 1)]
    } else {
        &[(0, 0)]
    };
    let opacity = ink.opacity.min(1.0);
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
        let (x, y) = if wide {
            (x.floor() as i64, y.floor() as i64)
        } else {
            (x.round() as i64, y.round() as i64)
        };
        for (dx, dy) in offsets {
            let (x, y) = (x + dx, y + dy);
            if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
                let pixel = image.get_pixel_mut(x as u32, y as u32);
                *pixel = Rgb(mix(pixel.0, ink.colour, opacity));
            }
        }
    }
}

/// Distance from `p` to the segment `a`-`b` (to `a` when the two coincide).
fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let s = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - s * dx).powi(2) + (p[1] - a[1] - s * dy).powi(2)).sqrt()
}
