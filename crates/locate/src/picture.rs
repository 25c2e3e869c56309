//! A picture of a subject track for people: a middle frame of every view side by side, the
//! projected 3D track as a polyline, the current centre as a disc and the suggested cube
//! around it.

use data::dataset::Session;
use data::picture::{draw_cube, pixel_of, view_panel, PANELS};
use data::track::SubjectTrack;
use data::DataError;
use draw::{disc, save_png, segment, side_by_side, Ink};
use geometry::Camera;
use image::RgbImage;
use std::path::Path;

/// The track where a frame was measured.
const MEASURED: [u8; 3] = [255, 220, 40];
/// The track where a frame was filled in.
const FILLED: [u8; 3] = [150, 150, 160];
/// The current centre.
const CENTRE: [u8; 3] = [240, 40, 40];
/// The suggested cube.
const CUBE: [u8; 3] = [80, 200, 255];

/// Writes [`track_picture`] to `path` as PNG, atomically.
pub fn draw_track(session: &Session, track: &SubjectTrack, path: &Path) -> Result<(), DataError> {
    Ok(save_png(&track_picture(session, track)?, path)?)
}

/// The middle frame of the track in every view of `session`, side by side: the whole track
/// projected as a polyline (yellow where measured, grey where filled in), the centre at that
/// frame as a red disc, and the suggested cube (side [`SubjectTrack::suggested_side`])
/// around it in blue. Views up to 200 pixels are enlarged twice, views over 640 reduced.
pub fn track_picture(session: &Session, track: &SubjectTrack) -> Result<RgbImage, DataError> {
    if track.is_empty() {
        return Err(DataError::session(
            &session.name,
            "the track has no frames to draw",
        ));
    }
    let frame = track.frames[track.len() / 2].min(session.frame_count.saturating_sub(1));
    let mut panels = Vec::with_capacity(session.view_count());
    for (view, camera) in session.rig.cameras().iter().enumerate() {
        let (mut panel, shown) = view_panel(&session.load_frame(view, frame)?, camera);
        draw_overlay(&mut panel, &shown, track, frame);
        panels.push(panel);
    }
    Ok(side_by_side(&panels, &PANELS))
}

/// Draws the track, the centre of `frame` and the cube around it with `camera` (sized like
/// `image`).
fn draw_overlay(image: &mut RgbImage, camera: &Camera, track: &SubjectTrack, frame: usize) {
    let pixel = |p: [f64; 3]| pixel_of(camera, p);
    if let Some(centre) = track.centre_at(frame) {
        draw_cube(image, camera, centre, track.suggested_side, CUBE);
    }
    for i in 1..track.len() {
        let colour = if track.confidence[i - 1] > 0.0 && track.confidence[i] > 0.0 {
            MEASURED
        } else {
            FILLED
        };
        if let (Some(p), Some(q)) = (pixel(track.centres[i - 1]), pixel(track.centres[i])) {
            segment(image, p, q, 2.0, Ink::stepped(colour));
        }
    }
    if let Some(p) = track.centre_at(frame).and_then(pixel) {
        disc(image, p, 5.0, Ink::sharp([255, 255, 255]));
        disc(image, p, 3.5, Ink::sharp(CENTRE));
    }
}
