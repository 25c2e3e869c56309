//! The figures of each view: over frames sampled evenly from a session, the share of
//! keypoint projections inside the subject's foreground (the largest foreground region the
//! label-free localiser finds, `locate`) in the frames where the view sees the subject, and
//! how often it does not (no foreground, or the keypoints' mean projects outside the image).

use crate::motion::known;
use crate::{QualityError, QualityOptions};
use data::dataset::Session;
use data::resample::downscale;
use geometry::pixel::{inside_image, rescale_pixel};
use geometry::Camera;
use locate::components::largest_component;
use locate::foreground::foreground_masks;
use locate::morphology::Mask;
use nalgebra::Point3;
use pose::PoseSequence;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// What one view shows of one frame's keypoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameView {
    /// The view has no subject foreground in this frame.
    NoForeground,
    /// The keypoints' mean projects outside the image (or behind the camera).
    Outside,
    /// The view sees the subject: of `projections` known keypoints, `inside` project onto
    /// its foreground.
    Seen {
        /// Known keypoints projected.
        projections: usize,
        /// Those that land on a foreground pixel.
        inside: usize,
    },
}

/// The mean of the known keypoints (`None` when none is known).
fn mean(keypoints: &[[f64; 3]]) -> Option<Point3<f64>> {
    let known: Vec<&[f64; 3]> = keypoints.iter().filter(|p| known(p)).collect();
    let n = known.len() as f64;
    (!known.is_empty())
        .then(|| Point3::from([0, 1, 2].map(|k| known.iter().map(|p| p[k]).sum::<f64>() / n)))
}

/// True when world point `p` projects, through `camera`, onto a foreground pixel of `mask`
/// (the mask may be smaller than the camera's image: pixels are rescaled with the
/// geometry crate's one convention and rounded to the nearest mask pixel).
fn lands_on(camera: &Camera, mask: &Mask, p: &Point3<f64>) -> bool {
    let Some(pixel) = camera.project(p) else {
        return false;
    };
    if !inside_image(pixel.x, pixel.y, camera.size) {
        return false;
    }
    let x = rescale_pixel(pixel.x, camera.size[0], mask.width as u32).round();
    let y = rescale_pixel(pixel.y, camera.size[1], mask.height as u32).round();
    let (x, y) = (
        x.clamp(0.0, (mask.width - 1) as f64),
        y.clamp(0.0, (mask.height - 1) as f64),
    );
    mask.data[y as usize * mask.width + x as usize] != 0
}

/// What `camera` shows of `keypoints` given the subject's foreground `mask` in its view
/// (`None`: no foreground found); `None` when no keypoint is known.
pub fn frame_view(
    camera: &Camera,
    mask: Option<&Mask>,
    keypoints: &[[f64; 3]],
) -> Option<FrameView> {
    let centre = mean(keypoints)?;
    let Some(mask) = mask else {
        return Some(FrameView::NoForeground);
    };
    let centre_seen = camera
        .project(&centre)
        .is_some_and(|c| inside_image(c.x, c.y, camera.size));
    if !centre_seen {
        return Some(FrameView::Outside);
    }
    let points: Vec<Point3<f64>> = keypoints
        .iter()
        .filter(|p| known(p))
        .map(|p| Point3::from(*p))
        .collect();
    Some(FrameView::Seen {
        projections: points.len(),
        inside: points.iter().filter(|p| lands_on(camera, mask, p)).count(),
    })
}

/// One view's counts over the sampled frames of one or more sessions.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ViewTally {
    /// The camera's name.
    pub camera: String,
    /// Sampled frames with a known keypoint.
    pub frames: usize,
    /// Of those, frames without a subject foreground in this view.
    pub no_foreground: usize,
    /// Of those, frames where the keypoints' mean projects outside the image.
    pub outside_image: usize,
    /// Keypoint projections in the frames where the view sees the subject.
    pub projections: usize,
    /// Of those, projections onto the subject's foreground.
    pub inside: usize,
}

impl ViewTally {
    /// Counts `view` in.
    pub fn add(&mut self, view: FrameView) {
        self.frames += 1;
        match view {
            FrameView::NoForeground => self.no_foreground += 1,
            FrameView::Outside => self.outside_image += 1,
            FrameView::Seen {
                projections,
                inside,
            } => {
                self.projections += projections;
                self.inside += inside;
            }
        }
    }

    /// Adds another tally of the same camera.
    pub fn merge(&mut self, other: &ViewTally) {
        self.frames += other.frames;
        self.no_foreground += other.no_foreground;
        self.outside_image += other.outside_image;
        self.projections += other.projections;
        self.inside += other.inside;
    }
}

/// The rows of `poses` the view figures sample: at most `options.frames`, spread evenly
/// over the rows with a known keypoint. An error when a row's frame is past the session's end.
pub fn sampled_rows(
    session: &Session,
    poses: &PoseSequence,
    source: &Path,
    options: &QualityOptions,
) -> Result<Vec<usize>, QualityError> {
    if let Some(&frame) = poses.frames.iter().find(|&&f| f >= session.frame_count) {
        return Err(QualityError::Mismatch {
            source_file: source.to_path_buf(),
            problem: format!(
                "frame {frame} is past the end of session {} ({} frames): are these the \
                 predictions of this dataset?",
                session.name, session.frame_count
            ),
        });
    }
    let rows: Vec<usize> = (0..poses.num_frames())
        .filter(|&t| poses.pose(t).iter().any(known))
        .collect();
    Ok(
        locate::background::sample_frames(rows.len(), options.frames)
            .into_iter()
            .map(|i| rows[i])
            .collect(),
    )
}

/// Every view's tally over the sampled frames of `session` (rig order), the keypoints
/// `poses` read from `source`. `progress(done, total)` is called as frames are read.
pub fn view_tallies(
    session: &Session,
    poses: &PoseSequence,
    source: &Path,
    options: &QualityOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<ViewTally>, QualityError> {
    let cameras = session.rig.cameras();
    if session.view_count() != cameras.len() {
        return Err(QualityError::Mismatch {
            source_file: session.calibration().to_path_buf(),
            problem: format!(
                "session {} has {} views of frames but {} cameras",
                session.name,
                session.view_count(),
                cameras.len()
            ),
        });
    }
    let rows = sampled_rows(session, poses, source, options)?;
    let mut tallies: Vec<ViewTally> = cameras
        .iter()
        .map(|c| ViewTally {
            camera: c.name.clone(),
            ..ViewTally::default()
        })
        .collect();
    if rows.is_empty() {
        return Ok(tallies);
    }
    let backgrounds = locate::estimate_backgrounds(session, &options.locate)?;
    for (done, &row) in rows.iter().enumerate() {
        let frame = poses.frames[row];
        let images = session.load_frame_set(frame)?;
        for (view, image) in images.iter().enumerate() {
            locate::background::check_size(session, view, frame, image)?;
        }
        let views: Vec<Option<FrameView>> = images
            .par_iter()
            .zip(&backgrounds)
            .zip(cameras)
            .map(|((image, background), camera)| {
                let (w, h) = background.image.dimensions();
                let masks = foreground_masks(&downscale(image, w, h), background, &options.locate);
                let subject = masks
                    .subject(&options.locate)
                    .map(|(region, _)| largest_component(region));
                frame_view(camera, subject.as_ref(), poses.pose(row))
            })
            .collect();
        for (tally, view) in tallies.iter_mut().zip(views) {
            if let Some(view) = view {
                tally.add(view);
            }
        }
        progress(done + 1, rows.len());
    }
    Ok(tallies)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::camera::intrinsics;
    use nalgebra::Vector3;

    /// A 40 x 20 camera 100 in front of the origin looking along +z at it, focal 100: world
    /// (x, y, 0) projects to pixel (x + 19.5, y + 9.5).
    fn camera() -> Camera {
        Camera::look_at(
            "cam",
            [40, 20],
            intrinsics(100.0, 100.0, 19.5, 9.5),
            Point3::new(0.0, 0.0, -100.0),
            Point3::origin(),
            Vector3::new(0.0, -1.0, 0.0),
        )
    }

    /// A 20 x 10 mask (half the camera's size) with columns 10..20 painted: the right half
    /// of the image, world x >= 0.5 (pixels 20..40 of the camera).
    fn right_half() -> Mask {
        let (width, height) = (20, 10);
        let data = (0..width * height)
            .map(|p| u8::from(p % width >= 10))
            .collect();
        Mask {
            width,
            height,
            data,
        }
    }

    #[test]
    fn the_camera_projects_as_the_tests_assume() {
        let p = camera().project(&Point3::new(3.0, -2.0, 0.0)).unwrap();
        approx::assert_relative_eq!(p.x, 22.5, epsilon = 1e-9);
        approx::assert_relative_eq!(p.y, 7.5, epsilon = 1e-9);
    }

    #[test]
    fn the_inside_share_counts_keypoints_on_the_painted_foreground() {
        // Three keypoints on the right half, one on the left, one unknown; mean inside.
        let keypoints = [
            [5.0, 0.0, 0.0],
            [10.0, 3.0, 0.0],
            [15.0, -3.0, 0.0],
            [-10.0, 0.0, 0.0],
            [f64::NAN; 3],
        ];
        let view = frame_view(&camera(), Some(&right_half()), &keypoints);
        assert_eq!(
            view,
            Some(FrameView::Seen {
                projections: 4,
                inside: 3
            })
        );
    }

    #[test]
    fn a_subject_out_of_the_image_or_without_foreground_is_out_of_view() {
        let far = [[100.0, 0.0, 0.0], [110.0, 0.0, 0.0]];
        assert_eq!(
            frame_view(&camera(), Some(&right_half()), &far),
            Some(FrameView::Outside)
        );
        let near = [[0.0; 3]];
        assert_eq!(
            frame_view(&camera(), None, &near),
            Some(FrameView::NoForeground)
        );
        assert_eq!(frame_view(&camera(), None, &[[f64::NAN; 3]]), None);
        let mut tally = ViewTally::default();
        tally.add(FrameView::Outside);
        tally.add(FrameView::NoForeground);
        tally.add(FrameView::Seen {
            projections: 4,
            inside: 3,
        });
        assert_eq!(
            (
                tally.frames,
                tally.outside_image,
                tally.no_foreground,
                tally.projections,
                tally.inside
            ),
            (3, 1, 1, 4, 3)
        );
    }
}
