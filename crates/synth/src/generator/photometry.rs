//! Light and sensor of the synthetic benchmark, applied to each rendered view: the lighting's
//! slow drift over a session and its flicker (mains light against the frame rate), each
//! camera's gain and white balance and its auto-exposure wandering slowly, and sensor noise
//! (shot noise growing with brightness, read noise in the dark). Deterministic in the seed:
//! the noise of a pixel is a hash of (seed, camera, frame, pixel, channel).

use crate::realism::Imaging;
use data::rng::Rng;
use image::RgbImage;
use std::f64::consts::TAU;

/// Frequency of the light's intensity ripple, Hz (lamps on 50 Hz mains flicker at 100 Hz).
const RIPPLE_HZ: f64 = 100.0;

/// Per-camera settings.
#[derive(Clone, Debug)]
struct CameraResponse {
    /// Gain per channel: the camera's own gain times its white balance.
    gain: [f64; 3],
    /// Auto-exposure's wander: two (frequency Hz, phase) terms.
    wander: [(f64, f64); 2],
    /// Phase of the flicker in this camera (exposures start at different times).
    flicker_phase: f64,
}

/// The light and the cameras of one session.
#[derive(Clone, Debug)]
pub struct Photometry {
    settings: Imaging,
    fps: f64,
    cameras: Vec<CameraResponse>,
    /// Lighting drift: period in seconds and phase.
    drift: (f64, f64),
    /// The flicker's apparent frequency at this frame rate, Hz.
    flicker_hz: f64,
    noise_seed: u64,
}

impl Photometry {
    /// Draws the response of `cameras` cameras and the session's light for a session of
    /// `frames` frames at `fps`.
    pub fn draw(
        settings: &Imaging,
        cameras: usize,
        frames: usize,
        fps: f64,
        rng: &mut Rng,
    ) -> Photometry {
        let e = settings.exposure;
        let cameras = (0..cameras)
            .map(|_| {
                let gain = 1.0 + 0.5 * e * rng.range(-1.0, 1.0);
                let balance = [
                    1.0 + 0.3 * e * rng.range(-1.0, 1.0),
                    1.0,
                    1.0 + 0.3 * e * rng.range(-1.0, 1.0),
                ];
                CameraResponse {
                    gain: balance.map(|b| gain * b),
                    wander: [
                        (rng.range(0.02, 0.08), rng.range(0.0, TAU)),
                        (rng.range(0.1, 0.3), rng.range(0.0, TAU)),
                    ],
                    flicker_phase: rng.range(0.0, TAU),
                }
            })
            .collect();
        let duration = frames as f64 / fps;
        // The ripple as the frame rate samples it; a multiple of the frame rate shows as the
        // slow beat of a mains frequency that drifts.
        let aliased = (RIPPLE_HZ - (RIPPLE_HZ / fps).round() * fps).abs();
        Photometry {
            settings: settings.clone(),
            fps,
            cameras,
            drift: (duration * rng.range(0.8, 2.0), rng.range(0.0, TAU)),
            flicker_hz: if aliased > 0.1 { aliased } else { 0.5 },
            noise_seed: rng.next_u64(),
        }
    }

    /// Gain per channel of camera `camera` in frame `t`.
    pub fn gain(&self, camera: usize, t: usize) -> [f64; 3] {
        let time = t as f64 / self.fps;
        let s = &self.settings;
        let c = &self.cameras[camera];
        let drift = 1.0 + s.drift * (TAU * time / self.drift.0 + self.drift.1).sin();
        let flicker = 1.0 + s.flicker * (TAU * self.flicker_hz * time + c.flicker_phase).sin();
        let [(f1, p1), (f2, p2)] = c.wander;
        let exposure = 1.0
            + s.exposure
                * (0.7 * (TAU * f1 * time + p1).sin() + 0.3 * (TAU * f2 * time + p2).sin());
        c.gain.map(|g| g * drift * flicker * exposure)
    }

    /// Applies the gain and the sensor noise of camera `camera` in frame `t` to `image`.
    pub fn apply(&self, image: &mut RgbImage, camera: usize, t: usize) {
        let gain = self.gain(camera, t).map(|g| g as f32);
        let sigma = self.settings.noise as f32;
        let stream = self
            .noise_seed
            .wrapping_add((camera as u64) << 40)
            .wrapping_add(t as u64);
        for (i, value) in image.iter_mut().enumerate() {
            let v = *value as f32 * gain[i % 3];
            let noisy = if sigma > 0.0 {
                // Shot noise grows with the signal; read noise remains at black.
                let spread = sigma * ((0.25 + v / 128.0) / 1.25).sqrt();
                v + spread * gaussian(stream, i as u64)
            } else {
                v
            };
            *value = noisy.round().clamp(0.0, 255.0) as u8;
        }
    }
}

/// A standard normal draw from a hash of (`stream`, `index`) (Box-Muller on two hashed
/// uniforms), so that every pixel's noise is fixed by the seed whatever the rendering order.
fn gaussian(stream: u64, index: u64) -> f32 {
    let mut rng = Rng::new(stream ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let u1 = rng.uniform().max(1e-12);
    let u2 = rng.uniform();
    ((-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realism::Realism;

    #[test]
    fn the_flicker_is_the_mains_ripple_aliased_by_the_frame_rate() {
        let settings = Realism::default().imaging;
        let at = |fps: f64| Photometry::draw(&settings, 2, 100, fps, &mut Rng::new(1)).flicker_hz;
        assert!((at(30.0) - 10.0).abs() < 1e-9);
        assert!((at(60.0) - 20.0).abs() < 1e-9);
        assert!(
            (at(25.0) - 0.5).abs() < 1e-9,
            "100 Hz at 25 fps beats slowly"
        );
    }

    #[test]
    fn gains_stay_within_the_settings_and_noise_has_the_stated_spread() {
        let settings = Realism::default().imaging;
        let light = Photometry::draw(&settings, 3, 900, 30.0, &mut Rng::new(4));
        let most = (1.0 + 0.5 * settings.exposure)
            * (1.0 + 0.3 * settings.exposure)
            * (1.0 + settings.drift)
            * (1.0 + settings.flicker)
            * (1.0 + settings.exposure);
        for t in 0..900 {
            for c in 0..3 {
                for g in light.gain(c, t) {
                    assert!(g > 0.0 && g <= most, "{g}");
                }
            }
        }
        let mut image = RgbImage::from_pixel(64, 64, image::Rgb([128, 128, 128]));
        let quiet = Imaging {
            exposure: 0.0,
            drift: 0.0,
            flicker: 0.0,
            ..settings.clone()
        };
        Photometry::draw(&quiet, 1, 10, 30.0, &mut Rng::new(2)).apply(&mut image, 0, 3);
        let values: Vec<f64> = image.iter().map(|&v| v as f64).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!((mean - 128.0).abs() < 0.3, "{mean}");
        assert!((sd - settings.noise).abs() < 0.25 * settings.noise, "{sd}");
    }
}
