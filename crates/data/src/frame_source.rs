//! Where a session's frames come from: folders of images, or per-camera videos, optionally
//! resized to one target size. A session's frames are a selection of the recording's (Rat7M
//! keeps every n-th mocap sample, Human3.6M its annotated images): each source also knows the
//! recording's own clock, so that a training pair's second frame can be read a set time after
//! the first whatever the selection kept.

use crate::error::DataError;
use crate::video::{FrameCache, VideoStream};
use image::RgbImage;
use std::path::PathBuf;

/// The frames of every view of one session.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum FrameSource {
    /// One folder of image files per view.
    ImageFolders {
        /// `files[view][i]`: the image of the `i`-th recorded frame (every view has each).
        files: Vec<Vec<PathBuf>>,
        /// Frame number of the `i`-th recorded frame on the recording's clock (increasing);
        /// `None`: `i`.
        numbers: Option<Vec<usize>>,
        /// `selected[t]` = recorded frame `i` of session frame `t`; `None`: `t`.
        selected: Option<Vec<usize>>,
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
    /// The same frames of the views `kept` only (indices, in the order given).
    pub fn views(&self, kept: &[usize]) -> FrameSource {
        match self {
            FrameSource::ImageFolders {
                files,
                numbers,
                selected,
                size,
            } => FrameSource::ImageFolders {
                files: kept.iter().map(|&v| files[v].clone()).collect(),
                numbers: numbers.clone(),
                selected: selected.clone(),
                size: *size,
            },
            FrameSource::Video(video) => FrameSource::Video(VideoFrames {
                views: kept.iter().map(|&v| video.views[v].clone()).collect(),
                size: video.size,
                cache: video.cache.clone(),
            }),
        }
    }

    /// Number of views.
    pub fn view_count(&self) -> usize {
        match self {
            FrameSource::ImageFolders { files, .. } => files.len(),
            FrameSource::Video(video) => video.views.len(),
        }
    }

    /// Frame `t` of `view`; `None` when the session has no such frame.
    pub fn load(&self, view: usize, t: usize) -> Option<Result<RgbImage, DataError>> {
        self.load_after(view, t, 0)
    }

    /// The frame `offset` frames of the recording's clock after session frame `t`, in view
    /// `view`; `None` when the recording has no such frame.
    pub fn load_after(
        &self,
        view: usize,
        t: usize,
        offset: usize,
    ) -> Option<Result<RgbImage, DataError>> {
        match self {
            FrameSource::ImageFolders { files, size, .. } => {
                let i = self.recorded_after(t, offset)?;
                Some(load_image(files.get(view)?.get(i)?, *size))
            }
            FrameSource::Video(video) => {
                let frame = video_frame(video.views.get(view)?, t)? + offset;
                let view = &video.views[view];
                (frame < view.stream.frame_count())
                    .then(|| view.stream.frame(frame, video.size, &video.cache))
            }
        }
    }

    /// True when every view has the frame `offset` frames after session frame `t`.
    pub fn has_after(&self, t: usize, offset: usize) -> bool {
        match self {
            FrameSource::ImageFolders { .. } => self.recorded_after(t, offset).is_some(),
            FrameSource::Video(video) => video.views.iter().all(|view| {
                video_frame(view, t).is_some_and(|f| f + offset < view.stream.frame_count())
            }),
        }
    }

    /// The recorded image `offset` clock frames after session frame `t`, if recorded.
    fn recorded_after(&self, t: usize, offset: usize) -> Option<usize> {
        let FrameSource::ImageFolders {
            files,
            numbers,
            selected,
            ..
        } = self
        else {
            return None;
        };
        let i = match selected {
            Some(map) => *map.get(t)?,
            None => t,
        };
        let recorded = files.first()?.len();
        match numbers {
            None => (i + offset < recorded).then_some(i + offset),
            Some(numbers) => {
                let wanted = numbers.get(i)? + offset;
                numbers.binary_search(&wanted).ok()
            }
        }
    }

    /// Every file the frames are decoded from (images or video chunks), view by view.
    pub fn files(&self) -> Vec<PathBuf> {
        match self {
            FrameSource::ImageFolders { files, .. } => files.iter().flatten().cloned().collect(),
            FrameSource::Video(video) => video
                .views
                .iter()
                .flat_map(|v| v.stream.chunks().iter().map(|c| c.path.clone()))
                .collect(),
        }
    }
}

/// The video frame of session frame `t` in `view`.
fn video_frame(view: &VideoView, t: usize) -> Option<usize> {
    match &view.frames {
        Some(map) => map.get(t).copied(),
        None => Some(t),
    }
}

/// Reads an image file as RGB, resized (bilinear) when `size` differs from its own.
fn load_image(path: &PathBuf, size: Option<[u32; 2]>) -> Result<RgbImage, DataError> {
    let image = image::open(path)
        .map_err(|e| DataError::image(path, e))?
        .into_rgb8();
    Ok(match size {
        Some([w, h]) if [image.width(), image.height()] != [w, h] => {
            image::imageops::resize(&image, w, h, image::imageops::FilterType::Triangle)
        }
        _ => image,
    })
}
