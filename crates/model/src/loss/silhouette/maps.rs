//! The subject's silhouette in the training frames, for the silhouette loss (ours, not the
//! paper's): per training session and view a background, the per-pixel median of frames
//! sampled over the session (without a subject that rests in most of them, as the
//! localiser makes it); per batch, each frame's foreground (the localiser's masks, at
//! the network's input size) as a map of distances to it. With the room cube the
//! backgrounds come from the stored frames; with subject-centred volumes they are made at
//! each view's full size from the videos and, for every frame, cut to the window its view
//! was cut to and resized as the frame was. The silhouette is every foreground region, or
//! (`silhouette_region = "subject"`) the largest, the one the localiser takes for the subject.
//! Only the images enter: no label, no ground truth.

use crate::frames::{windowed, BatchError, FrameStore};
use data::window::Window;
use data::{DataError, Dataset};
use image::RgbImage;
use locate::background::sample_frames;
use locate::components::largest_component;
use locate::foreground::foreground_masks;
use locate::{backgrounds_of_views, estimate_backgrounds, Background, LocateOptions};
use preset::SilhouetteRegion;
use std::borrow::Cow;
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

/// Where a frame set of a batch comes from: its training session and, with subject-centred
/// volumes, the window each view was cut to (rig order).
#[derive(Clone, Copy, Debug)]
pub struct FrameOrigin<'a> {
    /// Index into the training sessions.
    pub session: usize,
    /// The views' windows (`None` with the room cube).
    pub windows: Option<&'a [Window]>,
}

/// The backgrounds of every view of every training session, `[session][view]` (empty for a
/// session with no frames).
#[derive(Debug)]
enum Backgrounds {
    /// At the network's input size: every stored frame of a view shows the same part of the
    /// scene (the room cube).
    Input(Vec<Vec<Background>>),
    /// At each view's full size: cut to each frame's window (subject-centred volumes).
    Full(Vec<Vec<Background>>),
}

/// The backgrounds the silhouettes of a run's training frames are found against.
#[derive(Debug)]
pub struct Silhouettes {
    backgrounds: Backgrounds,
    options: LocateOptions,
    region: SilhouetteRegion,
    views: usize,
    size: u32,
}

impl Silhouettes {
    /// Backgrounds from `store` (room cube): for each session, [`BACKGROUND_FRAMES`] of its
    /// rows `session_rows[s]` (in time order) sampled evenly.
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
                let samples: Vec<(Vec<RgbImage>, [u32; 2])> = (0..views)
                    .map(|view| {
                        let samples = (0..picked.len())
                            .map(|set| view_image(&pixels, set, view, views, size))
                            .collect();
                        (samples, [size, size])
                    })
                    .collect();
                Ok(backgrounds_of_views(&samples, &options))
            })
            .collect::<Result<_, BatchError>>()?;
        Ok(Silhouettes::at_input_size(backgrounds, views, size))
    }

    /// Backgrounds at full size from the videos of `sessions` (indices into
    /// `dataset.sessions`, subject-centred volumes): [`BACKGROUND_FRAMES`] frames sampled
    /// evenly over each session, every view at its own size; the silhouettes are found at
    /// the input size `size`.
    pub fn from_videos(
        dataset: &Dataset,
        sessions: &[usize],
        size: u32,
    ) -> Result<Self, DataError> {
        let full = LocateOptions {
            background_frames: BACKGROUND_FRAMES,
            work_size: u32::MAX,
            ..LocateOptions::default()
        };
        let backgrounds = sessions
            .iter()
            .map(|&s| estimate_backgrounds(&dataset.sessions[s], &full))
            .collect::<Result<Vec<_>, _>>()?;
        let views = backgrounds.first().map_or(0, Vec::len);
        Ok(Silhouettes::at_full_size(backgrounds, views, size))
    }

    /// Silhouettes against known backgrounds at the input size: `[session][view]`, each
    /// `size` x `size` pixels, with the localiser's default settings.
    pub fn at_input_size(backgrounds: Vec<Vec<Background>>, views: usize, size: u32) -> Self {
        Silhouettes {
            backgrounds: Backgrounds::Input(backgrounds),
            options: LocateOptions::default(),
            region: SilhouetteRegion::All,
            views,
            size,
        }
    }

    /// Silhouettes against known full-size backgrounds (`[session][view]`), cut to each
    /// frame's windows and found at the input size `size`.
    pub fn at_full_size(backgrounds: Vec<Vec<Background>>, views: usize, size: u32) -> Self {
        Silhouettes {
            backgrounds: Backgrounds::Full(backgrounds),
            ..Silhouettes::at_input_size(Vec::new(), views, size)
        }
    }

    /// The same backgrounds, measuring `region` of the foreground.
    pub fn measuring(self, region: SilhouetteRegion) -> Self {
        Silhouettes { region, ..self }
    }

    /// The background of view `view` of a frame from `origin`, at the input size: `None`
    /// when the session has none, or (subject-centred volumes) the frame has no window.
    fn background(&self, origin: &FrameOrigin, view: usize) -> Option<Cow<'_, Background>> {
        match &self.backgrounds {
            Backgrounds::Input(all) => all[origin.session].get(view).map(Cow::Borrowed),
            Backgrounds::Full(all) => {
                let full = all[origin.session].get(view)?;
                let window = origin.windows?.get(view)?;
                Some(Cow::Owned(Background {
                    image: rgb_image(&windowed(&full.image, window, self.size)),
                    full_size: [self.size, self.size],
                    ..full.clone()
                }))
            }
        }
    }

    /// The silhouettes of `N` frame sets read by [`FrameStore::read`], set `n` from
    /// `origins[n]`.
    pub fn maps(&self, pixels: &[u8], origins: &[FrameOrigin], device: Device) -> SilhouetteMaps {
        let side = self.size as usize;
        let scale = 2.0 / self.size as f32;
        let mut distances = vec![0f32; origins.len() * self.views * side * side];
        let mut found = vec![false; origins.len() * self.views];
        let blocks = distances
            .chunks_exact_mut(side * side)
            .zip(found.iter_mut());
        for (i, (block, found)) in blocks.enumerate() {
            let (set, view) = (i / self.views, i % self.views);
            let Some(background) = self.background(&origins[set], view) else {
                continue;
            };
            let image = view_image(pixels, set, view, self.views, self.size);
            let masks = foreground_masks(&image, &background, &self.options);
            let Some((region, _)) = masks.subject(&self.options) else {
                continue;
            };
            *found = true;
            let distances = match self.region {
                SilhouetteRegion::All => region.distances(),
                SilhouetteRegion::Subject => largest_component(region).distances(),
            };
            for (out, d) in block.iter_mut().zip(distances) {
                *out = d * scale;
            }
        }
        let (n, v, s) = (origins.len() as i64, self.views as i64, side as i64);
        SilhouetteMaps {
            distances: Tensor::from_slice(&distances)
                .view([n, v, 1, s, s])
                .to_device(device),
            found: Tensor::from_slice(&found).view([n, v]).to_device(device),
        }
    }
}

/// A `[3, H, W]` u8 tensor as an image.
fn rgb_image(planes: &Tensor) -> RgbImage {
    let (h, w) = (planes.size()[1] as u32, planes.size()[2] as u32);
    let interleaved =
        Vec::<u8>::try_from(planes.permute([1, 2, 0]).contiguous().view([-1])).unwrap_or_default();
    RgbImage::from_raw(w, h, interleaved).unwrap_or_else(|| RgbImage::new(w, h))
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
    const ROOM: FrameOrigin = FrameOrigin {
        session: 0,
        windows: None,
    };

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
        Silhouettes::at_input_size(vec![vec![background]], 1, SIZE)
    }

    #[test]
    fn a_bright_block_on_the_floor_is_the_silhouette() {
        let mut frame = floor();
        for y in 4..8 {
            for x in 9..13 {
                frame.put_pixel(x, y, Rgb([220, 160, 90]));
            }
        }
        let maps = silhouettes().maps(&planes(&frame), &[ROOM], Device::Cpu);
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
    fn measuring_the_subject_leaves_out_a_smaller_region_elsewhere() {
        let mut frame = floor();
        let mut paint = |xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
            for y in ys {
                for x in xs.clone() {
                    frame.put_pixel(x, y, Rgb([220, 160, 90]));
                }
            }
        };
        paint(9..13, 4..8);
        paint(1..4, 11..14);
        let pixel = 2.0 / SIZE as f32;
        let at = |silhouettes: Silhouettes, x: usize, y: usize| {
            let maps = silhouettes.maps(&planes(&frame), &[ROOM], Device::Cpu);
            Vec::<f32>::try_from(maps.distances.view([-1])).unwrap()[y * SIZE as usize + x]
        };
        assert_eq!(at(silhouettes(), 2, 12), 0.0, "every region");
        let subject = silhouettes().measuring(SilhouetteRegion::Subject);
        // From (2, 12) to the block's nearest pixel (9, 7): 7 across, 5 up.
        assert!((at(subject, 2, 12) - (49.0f32 + 25.0).sqrt() * pixel).abs() < 1e-5);
    }

    #[test]
    fn a_full_size_background_is_cut_to_the_frames_window() {
        // A 32-pixel floor with an 8 x 8 block at columns 16..24, rows 8..16. The window
        // (x0 8, y0 0, side 32) reaches past the image's right edge (black in the frame and
        // in the background alike) and is halved to the 16-pixel input: the block lands at
        // columns 4..8, rows 4..8 of the input.
        let full = RgbImage::from_fn(32, 32, |x, y| {
            let v = 100 + ((x * 7 + y * 3) % 5) as u8;
            Rgb([v, v, v])
        });
        let mut frame = full.clone();
        for y in 8..16 {
            for x in 16..24 {
                frame.put_pixel(x, y, Rgb([220, 160, 90]));
            }
        }
        let background = Background::from_samples(&[full], [32, 32], &LocateOptions::default());
        let silhouettes = Silhouettes::at_full_size(vec![vec![background]], 1, SIZE);
        let window = Window {
            x0: 8,
            y0: 0,
            side: 32,
        };
        let pixels = Vec::<u8>::try_from(windowed(&frame, &window, SIZE).view([-1])).unwrap();
        let windows = [window];
        let cut = FrameOrigin {
            session: 0,
            windows: Some(&windows),
        };
        let maps = silhouettes.maps(&pixels, &[cut], Device::Cpu);
        assert!(bool::try_from(maps.found.view([-1]).get(0)).unwrap());
        let d = Vec::<f32>::try_from(maps.distances.view([-1])).unwrap();
        let at = |x: usize, y: usize| d[y * SIZE as usize + x];
        let pixel = 2.0 / SIZE as f32;
        assert_eq!(at(5, 5), 0.0, "inside the block");
        assert!((at(0, 5) - 4.0 * pixel).abs() < 1e-6, "4 pixels left of it");
        assert!(
            (at(15, 5) - 8.0 * pixel).abs() < 1e-6,
            "8 pixels right of it (in the black)"
        );
        // Without its window the frame has no background to be compared with.
        let uncut = silhouettes.maps(&pixels, &[ROOM], Device::Cpu);
        assert!(!bool::try_from(uncut.found.view([-1]).get(0)).unwrap());
    }

    #[test]
    fn an_empty_scene_has_no_silhouette() {
        let maps = silhouettes().maps(&planes(&floor()), &[ROOM], Device::Cpu);
        assert!(!bool::try_from(maps.found.view([-1]).get(0)).unwrap());
        assert_eq!(
            maps.distances.abs().sum(tch::Kind::Float).double_value(&[]),
            0.0
        );
    }
}
