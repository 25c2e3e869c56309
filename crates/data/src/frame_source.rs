//! Where a session's frames come from: folders of images, or per-camera videos (with a map
//! from session frames to video frames), optionally resized to one target size.

use crate::error::DataError;
use crate::video::{FrameCache, VideoStream};
use image::RgbImage;
use std::path::PathBuf;

/// The frames of every view of one session.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum FrameSource {
    /// One folder of image files per view; `files[view][t]`.
    ImageFolders {
        files: Vec<Vec<PathBuf>>,
        /// Resize every image to this `[width, height]`.
        size: Option<[u32; 2]>,
    },
    /// One video stream per view.
    Video(VideoFrames),
}

/// One view's video and which of its frames each session frame is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct VideoView {
    pub stream: VideoStream,
    /// `frames[t]` = video frame of session frame `t`; `None`: the same index.
    pub frames: Option<Vec<usize>>,
}

/// The video views of a session, decoded to one size through a shared cache.
#[derive(Clone, Debug)]
pub(crate) struct VideoFrames {
    pub views: Vec<VideoView>,
    pub size: Option<[u32; 2]>,
    pub cache: FrameCache,
}

impl PartialEq for VideoFrames {
    /// The cache is a performance detail, not content.
    fn eq(&self, other: &Self) -> bool {
        self.views == other.views && self.size == other.size
    }
}

impl FrameSource {
    /// Number of views.
    pub fn view_count(&self) -> usize {
        match self {
            FrameSource::ImageFolders { files, .. } => files.len(),
            FrameSource::Video(video) => video.views.len(),
        }
    }

    /// Frame `t` of `view`; `None` when the session has no such frame.
    pub fn load(&self, view: usize, t: usize) -> Option<Result<RgbImage, DataError>> {
        match self {
            FrameSource::ImageFolders { files, size } => {
                let path = files.get(view)?.get(t)?;
                Some(load_image(path, *size))
            }
            FrameSource::Video(video) => {
                let view = video.views.get(view)?;
                let frame = match &view.frames {
                    Some(map) => *map.get(t)?,
                    None => t,
                };
                Some(view.stream.frame(frame, video.size, &video.cache))
            }
        }
    }
}

/// Reads an image file as RGB, resized (bilinear) when `size` differs from its own.
fn load_image(path: &PathBuf, size: Option<[u32; 2]>) -> Result<RgbImage, DataError> {
    let image = image::open(path)
        .map_err(|e| DataError::Image {
            path: path.clone(),
            message: e.to_string(),
        })?
        .into_rgb8();
    Ok(match size {
        Some([w, h]) if [image.width(), image.height()] != [w, h] => {
            image::imageops::resize(&image, w, h, image::imageops::FilterType::Triangle)
        }
        _ => image,
    })
}
