//! Frames -> tensors: the resized frames of chosen sessions preloaded once into one u8
//! tensor, and float batches gathered from it by index (no image decoding in the loop).

use data::Dataset;
use rayon::prelude::*;
use tch::{Device, Kind, Tensor};

/// Why frames could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("session '{session}', frame {frame}: {message}")]
    Frame {
        session: String,
        frame: usize,
        message: String,
    },
    #[error(
        "session '{session}': view '{view}' has frames of {got:?} pixels but its camera says {want:?}"
    )]
    Size {
        session: String,
        view: String,
        got: [u32; 2],
        want: [u32; 2],
    },
}

/// Every frame of some sessions, all views, resized to `size` x `size`.
pub struct FrameStore {
    /// `[frames, views, 3, size, size]` u8 on the CPU.
    frames: Tensor,
    /// Index into `frames` of each stored session's first frame.
    offsets: Vec<usize>,
    /// Frames of each stored session.
    counts: Vec<usize>,
}

impl FrameStore {
    /// Loads sessions `sessions` (indices into `dataset.sessions`) with the cameras
    /// `views` (indices into the rig), resizing each frame to `size` x `size` with the
    /// half-pixel-centre rule of [`geometry::Camera::resized`]. `progress(done, total)`
    /// is called after every frame set.
    pub fn load(
        dataset: &Dataset,
        sessions: &[usize],
        views: &[usize],
        size: u32,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<FrameStore, BatchError> {
        let counts: Vec<usize> = sessions
            .iter()
            .map(|&s| dataset.sessions[s].frame_count)
            .collect();
        let total: usize = counts.iter().sum();
        let offsets = counts
            .iter()
            .scan(0, |next, &count| {
                let offset = *next;
                *next += count;
                Some(offset)
            })
            .collect();
        let frames: Vec<(usize, usize)> = sessions
            .iter()
            .flat_map(|&s| (0..dataset.sessions[s].frame_count).map(move |t| (s, t)))
            .collect();
        let mut sets = Vec::with_capacity(total);
        for chunk in frames.chunks(LOAD_CHUNK) {
            // PNG decoding dominates: decode a chunk in parallel, then resize with libtorch.
            let decoded: Vec<Result<Vec<image::RgbImage>, BatchError>> = chunk
                .par_iter()
                .map(|&(s, t)| decode_frame_set(dataset, s, t, views))
                .collect();
            for images in decoded {
                sets.push(resize_set(&images?, size));
                progress(sets.len(), total);
            }
        }
        Ok(FrameStore {
            frames: Tensor::stack(&sets, 0),
            offsets,
            counts,
        })
    }

    /// Bytes held by the preloaded frames.
    pub fn bytes(&self) -> usize {
        self.frames.numel()
    }

    /// Number of stored sessions.
    pub fn session_count(&self) -> usize {
        self.counts.len()
    }

    /// Frames of the `i`-th stored session.
    pub fn frame_count(&self, session: usize) -> usize {
        self.counts[session]
    }

    /// Row of frame `t` of the `i`-th stored session.
    pub fn row(&self, session: usize, t: usize) -> i64 {
        (self.offsets[session] + t) as i64
    }

    /// Frame sets at `rows` as floats in [0, 1] on `device`: `[rows, views, 3, size, size]`.
    pub fn gather(&self, rows: &[i64], device: Device) -> Tensor {
        let index = Tensor::from_slice(rows);
        self.frames
            .index_select(0, &index)
            .to_device(device)
            .to_kind(Kind::Float)
            / 255.0
    }
}

/// Frame sets decoded in parallel per chunk while preloading.
const LOAD_CHUNK: usize = 64;

/// Frame `t` of session `session` seen by cameras `views` (rig indices), resized:
/// `[views, 3, size, size]` u8. Each image must have its camera's size.
pub fn frame_set_tensor(
    dataset: &Dataset,
    session: usize,
    t: usize,
    views: &[usize],
    size: u32,
) -> Result<Tensor, BatchError> {
    Ok(resize_set(
        &decode_frame_set(dataset, session, t, views)?,
        size,
    ))
}

/// The images of cameras `views` at frame `t`, each checked against its camera's size.
fn decode_frame_set(
    dataset: &Dataset,
    session: usize,
    t: usize,
    views: &[usize],
) -> Result<Vec<image::RgbImage>, BatchError> {
    let session = &dataset.sessions[session];
    let cameras = session.rig.cameras();
    let frame_error = |message: String| BatchError::Frame {
        session: session.name.clone(),
        frame: t,
        message,
    };
    let images = session
        .load_views(views, t)
        .map_err(|e| frame_error(e.to_string()))?;
    let mut chosen = Vec::with_capacity(views.len());
    for (&v, image) in views.iter().zip(images) {
        let got = [image.width(), image.height()];
        if got != cameras[v].size {
            return Err(BatchError::Size {
                session: session.name.clone(),
                view: cameras[v].name.clone(),
                got,
                want: cameras[v].size,
            });
        }
        chosen.push(image);
    }
    Ok(chosen)
}

/// Images `[views]` -> `[views, 3, size, size]` u8.
fn resize_set(images: &[image::RgbImage], size: u32) -> Tensor {
    let resized: Vec<Tensor> = images
        .iter()
        .map(|i| resize_u8(&image_tensor(i), size))
        .collect();
    Tensor::stack(&resized, 0)
}

/// An RGB image as a `[3, H, W]` u8 tensor.
pub fn image_tensor(image: &image::RgbImage) -> Tensor {
    let (w, h) = (image.width() as i64, image.height() as i64);
    Tensor::from_slice(image.as_raw())
        .view([h, w, 3])
        .permute([2, 0, 1])
}

/// Resizes a `[3, H, W]` u8 image to `[3, size, size]` u8, half-pixel-centre rule:
/// area averaging when both factors are exact integers, bilinear (align_corners = false)
/// otherwise; rounded to the nearest integer.
pub fn resize_u8(image: &Tensor, size: u32) -> Tensor {
    let (h, w) = (image.size()[1], image.size()[2]);
    let size = size as i64;
    let float = image.to_kind(Kind::Float).unsqueeze(0);
    let resized = if h == size && w == size {
        float
    } else if h % size == 0 && w % size == 0 {
        float.avg_pool2d(
            [h / size, w / size],
            [h / size, w / size],
            [0, 0],
            false,
            true,
            None,
        )
    } else {
        float.upsample_bilinear2d([size, size], false, None, None)
    };
    resized
        .squeeze_dim(0)
        .round()
        .clamp(0.0, 255.0)
        .to_kind(Kind::Uint8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_factor_is_the_block_mean() {
        // 4x4 image, channel value = row*4 + col -> 2x2 means of 2x2 blocks.
        let values: Vec<u8> = (0..3).flat_map(|_| 0u8..16).collect();
        let image = Tensor::from_slice(&values).view([3, 4, 4]);
        let small = resize_u8(&image, 2);
        let got: Vec<u8> = Vec::try_from(small.get(0).flatten(0, -1)).unwrap();
        // blocks: (0,1,4,5)=2.5 ->2 (round half even), (2,3,6,7)=4.5->4, 10.5->10, 12.5->12
        assert_eq!(got, vec![2, 4, 10, 12]);
    }

    #[test]
    fn bilinear_samples_at_half_pixel_centres() {
        // 1-D ramp 0, 30, 60 (width 3) resized to width 2: output centres map to
        // input u = (x + 0.5) * 1.5 - 0.5 = 0.25 and 1.75 -> 7.5 and 52.5.
        let row = [0u8, 30, 60];
        let values: Vec<u8> = (0..3 * 3).flat_map(|_| row).collect();
        let image = Tensor::from_slice(&values).view([3, 3, 3]);
        let small = resize_u8(&image, 2);
        let got: Vec<u8> = Vec::try_from(small.get(0).get(0)).unwrap();
        assert_eq!(got, vec![8, 52]);
    }

    #[test]
    fn image_tensor_is_channel_first() {
        let image = image::RgbImage::from_fn(3, 2, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let t = image_tensor(&image);
        assert_eq!(t.size(), vec![3, 2, 3]);
        assert_eq!(t.int64_value(&[0, 1, 2]), 2);
        assert_eq!(t.int64_value(&[1, 1, 2]), 1);
        assert_eq!(t.int64_value(&[2, 0, 0]), 7);
    }
}
