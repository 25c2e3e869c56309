//! The subject's silhouette in the training frames, for the silhouette loss (ours, not the
//! paper's): per training session and view a background, the per-pixel median of frames
//! sampled from the frame store; per batch, each frame's foreground (the localiser's masks,
//! at the network's input size) as a map of distances to it. Only the images enter: no
//! label, no ground truth.

use crate::frames::{BatchError, FrameStore};
use data::locate::background::sample_frames;
use data::locate::foreground::foreground_masks;
use data::locate::{Background, LocateOptions};
use image::RgbImage;
use tch::{Device, Tensor};

/// Frames sampled per session for its backgrounds (the localiser's default).
const BACKGROUND_FRAMES: usize = 32;

/// Where the subject is in the frames of a batch, as the silhouette loss reads it.
#[derive(Debug)]
pub struct SilhouetteMaps {
    /// `[N, V, 1, S, S]`: per pixel, the distance to the nearest foreground pixel of its
    /// view, normalized image units (`2 / S` per pixel, as the keypoints' projections).
    pub distances: Tensor,
    /// `[N, V]` bool: the view has a silhouette in that frame (the foreground is at least
    /// the localiser's `min_area` and at most its `max_foreground_fraction` of the image).
    /// The silhouette is the localiser's region mask (thresholded, shadows removed, opened,
    /// thin parts restored), or the unopened mask when the opening leaves less than
    /// `min_area` (a subject a few pixels wide at the input size).
    pub found: Tensor,
}

/// The silhouettes of a pair's two frame sets.
#[derive(Debug)]
pub struct PairSilhouettes {
    /// Frames t.
    pub t: SilhouetteMaps,
    /// Frames t + k.
    pub tk: SilhouetteMaps,
}

/// The background of every view of every training session, at the network's input size.
#[derive(Debug)]
pub struct Silhouettes {
    /// `[session][view]`; empty for a session with no frames in the store.
    backgrounds: Vec<Vec<Background>>,
    options: LocateOptions,
    views: usize,
    size: u32,
}

impl Silhouettes {
    /// Backgrounds from `store`: for each session, [`BACKGROUND_FRAMES`] of its rows
    /// `session_rows[s]` (in time order) sampled evenly.
    pub fn new(store: &FrameStore, session_rows: &[Vec<i64>]) -> Result<Self, BatchError> {
        let options = LocateOptions::default();
        let (views, size) = (store.views(), store.size());
        let backgrounds = session_rows
            .iter()
            .map(|rows| {
                if rows.is_empty() {
                    return Ok(Vec::new());
                }
                let picked: Vec<i64> = sample_frames(rows.len(), BACKGROUND_FRAMES)
                    .into_iter()
                    .map(|i| rows[i])
                    .collect();
                let pixels = store.read(&picked)?;
                Ok((0..views)
                    .map(|view| {
                        let samples: Vec<RgbImage> = (0..picked.len())
                            .map(|set| view_image(&pixels, set, view, views, size))
                            .collect();
                        Background::from_samples(&samples, [size, size], &options)
                    })
                    .collect())
            })
            .collect::<Result<_, BatchError>>()?;
        Ok(Silhouettes::from_backgrounds(backgrounds, views, size))
    }

    /// Silhouettes against known backgrounds: `[session][view]`, each `size` x `size`
    /// pixels, with the localiser's default settings.
    pub fn from_backgrounds(backgrounds: Vec<Vec<Background>>, views: usize, size: u32) -> Self {
        Silhouettes {
            backgrounds,
            options: LocateOptions::default(),
            views,
            size,
        }
    }

    /// The silhouettes of `N` frame sets read by [`FrameStore::read`], set `n` from training
    /// session `sessions[n]`.
    pub fn maps(&self, pixels: &[u8], sessions: &[usize], device: Device) -> SilhouetteMaps {
        let side = self.size as usize;
        let scale = 2.0 / self.size as f32;
        let mut distances = vec![0f32; sessions.len() * self.views * side * side];
        let mut found = vec![false; sessions.len() * self.views];
        let blocks = distances
            .chunks_exact_mut(side * side)
            .zip(found.iter_mut());
        for (i, (block, found)) in blocks.enumerate() {
            let (set, view) = (i / self.views, i % self.views);
            let Some(background) = self.backgrounds[sessions[set]].get(view) else {
                continue;
            };
            let image = view_image(pixels, set, view, self.views, self.size);
            let masks = foreground_masks(&image, background, &self.options);
            let Some((region, _)) = masks.subject(&self.options) else {
                continue;
            };
            *found = true;
            for (out, d) in block.iter_mut().zip(region.distances()) {
                *out = d * scale;
            }
        }
        let (n, v, s) = (sessions.len() as i64, self.views as i64, side as i64);
        SilhouetteMaps {
            distances: Tensor::from_slice(&distances)
                .view([n, v, 1, s, s])
                .to_device(device),
            found: Tensor::from_slice(&found).view([n, v]).to_device(device),
        }
    }
}

/// View `view` of frame set `set` in `[N, V, 3, S, S]` pixels, as an image.
fn view_image(pixels: &[u8], set: usize, view: usize, views: usize, size: u32) -> RgbImage {
    let plane = (size * size) as usize;
    let start = (set * views + view) * 3 * plane;
    let channels = &pixels[start..start + 3 * plane];
    let interleaved: Vec<u8> = (0..plane)
        .flat_map(|p| [channels[p], channels[plane + p], channels[2 * plane + p]])
        .collect();
    RgbImage::from_raw(size, size, interleaved).unwrap_or_else(|| RgbImage::new(size, size))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    const SIZE: u32 = 16;

    /// A grey floor with a little texture (so the noise threshold is the floor of 15 grey
    /// levels), as `[V = 1, 3, S, S]` pixels.
    fn floor() -> RgbImage {
        RgbImage::from_fn(SIZE, SIZE, |x, y| {
            let v = 100 + ((x * 7 + y * 3) % 5) as u8;
            Rgb([v, v, v])
        })
    }

    /// `image` as one `[1, 3, S, S]` frame set.
    fn planes(image: &RgbImage) -> Vec<u8> {
        (0..3)
            .flat_map(|c| image.pixels().map(move |p| p.0[c]))
            .collect()
    }

    fn silhouettes() -> Silhouettes {
        let background =
            Background::from_samples(&[floor()], [SIZE, SIZE], &LocateOptions::default());
        Silhouettes::from_backgrounds(vec![vec![background]], 1, SIZE)
    }

    #[test]
    fn a_bright_block_on_the_floor_is_the_silhouette() {
        let mut frame = floor();
        for y in 4..8 {
            for x in 9..13 {
                frame.put_pixel(x, y, Rgb([220, 160, 90]));
            }
        }
        let maps = silhouettes().maps(&planes(&frame), &[0], Device::Cpu);
        assert!(bool::try_from(maps.found.view([-1]).get(0)).unwrap());
        let d = Vec::<f32>::try_from(maps.distances.view([-1])).unwrap();
        let at = |x: usize, y: usize| d[y * SIZE as usize + x];
        let pixel = 2.0 / SIZE as f32;
        assert_eq!(at(10, 5), 0.0, "inside the block");
        assert!((at(5, 5) - 4.0 * pixel).abs() < 1e-6, "4 pixels left of it");
        assert!((at(12, 11) - 4.0 * pixel).abs() < 1e-6, "4 pixels below it");
        assert!(
            (at(0, 0) - (81.0f32 + 16.0).sqrt() * pixel).abs() < 1e-5,
            "the far corner"
        );
    }

    #[test]
    fn an_empty_scene_has_no_silhouette() {
        let maps = silhouettes().maps(&planes(&floor()), &[0], Device::Cpu);
        assert!(!bool::try_from(maps.found.view([-1]).get(0)).unwrap());
        assert_eq!(
            maps.distances.abs().sum(tch::Kind::Float).double_value(&[]),
            0.0
        );
    }
}
