//! Frames -> tensors: decoded frame sets checked against their cameras and resized to the
//! square network input (the half-pixel-centre rule of `geometry::Camera::resized`), and the
//! training frames stored on disk ([`store`]).

pub mod store;

pub use store::{pixels_tensor, FrameKey, FrameRequest, FrameStore, StoreSpec, StoreStatus};

use data::window::Window;
use data::Dataset;
use rayon::prelude::*;
use std::path::PathBuf;
use tch::{Kind, Tensor};

/// Why frames could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A frame of some view could not be read or decoded.
    #[error("session '{session}', frame {frame}: {source}")]
    Frame {
        /// The session.
        session: String,
        /// The session frame index t.
        frame: usize,
        /// Why the frame could not be loaded (boxed: a `DataError` is large).
        #[source]
        source: Box<data::DataError>,
    },
    /// A view's frames are not of the size its camera was calibrated at.
    #[error(
        "session '{session}': view '{view}' has frames of {got:?} pixels but its camera says {want:?}"
    )]
    Size {
        /// The session.
        session: String,
        /// The camera's name.
        view: String,
        /// The frame's `[width, height]`, pixels.
        got: [u32; 2],
        /// The camera's `[width, height]`, pixels.
        want: [u32; 2],
    },
    /// The frame store's file is unusable, or a frame set does not fit it.
    #[error("frame cache {}: {problem}", path.display())]
    Cache {
        /// The store's file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The frame store's file or folder could not be read or created.
    #[error("frame cache {}: {source}", path.display())]
    CacheIo {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A subject cube's windows could not be placed for a frame set.
    #[error("session '{session}', frame {frame}: {source}")]
    Window {
        /// The session.
        session: String,
        /// The frame.
        frame: usize,
        /// Why.
        #[source]
        source: Box<crate::ModelError>,
    },
    /// The frame store's file could not be written atomically.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}

/// The frame `offset` frames of the recording's clock after frame `t` of session `session`
/// (offset 0: frame `t`), seen by cameras `views` (rig indices), each image cut to its view's
/// window when `windows` are given (one per entry of `views`: a subject-centred volume), then
/// resized: `[views, 3, size, size]` u8. Each image must have its camera's size.
pub fn frame_set_tensor(
    dataset: &Dataset,
    session: usize,
    (t, offset): (usize, usize),
    views: &[usize],
    windows: Option<&[Window]>,
    size: u32,
) -> Result<Tensor, BatchError> {
    let images = decode_frame_set(dataset, session, (t, offset), views)?;
    let resized: Vec<Tensor> = match windows {
        Some(windows) => images
            .iter()
            .zip(windows)
            .map(|(image, window)| windowed(image, window, size))
            .collect(),
        None => images
            .iter()
            .map(|image| resize_u8(&image_tensor(image), size))
            .collect(),
    };
    Ok(Tensor::stack(&resized, 0))
}

/// `image` cut to `window` and resized to the square network input: `[3, size, size]` u8,
/// as a subject-centred volume's frames are stored.
pub fn windowed(image: &image::RgbImage, window: &Window, size: u32) -> Tensor {
    resize_u8(&image_tensor(&window.cut(image)), size)
}

/// The images of cameras `views` `offset` clock frames after frame `t`, each checked against
/// its camera's size.
fn decode_frame_set(
    dataset: &Dataset,
    session: usize,
    (t, offset): (usize, usize),
    views: &[usize],
) -> Result<Vec<image::RgbImage>, BatchError> {
    let session = &dataset.sessions[session];
    let cameras = session.rig.cameras();
    let images = views
        .par_iter()
        .map(|&view| session.load_frame_after(view, t, offset))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| BatchError::Frame {
            session: session.name.clone(),
            frame: t,
            source: Box::new(source),
        })?;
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
