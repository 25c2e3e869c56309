//! A picture of a subject track for people: a middle frame of every view side by side, the
//! projected 3D track as a polyline, the current centre as a disc and the suggested cube
//! around it.

use data::dataset::Session;
use data::picture::{
    draw_cube, draw_disc, draw_line, pixel_of, save_png, side_by_side, view_panel,
};
use data::track::SubjectTrack;
use data::DataError;
use geometry::Camera;
use image::{Rgb, RgbImage};
use std::path::Path;
/// The track where a frame was measured.
const MEASURED: Rgb<u8> = Rgb([255, 220, 40]);
/// The track where a frame was filled in.
const FILLED: Rgb<u8> = Rgb([150, 150, 160]);
/// The current centre.
const CENTRE: Rgb<u8> = Rgb([240, 40, 40]);
/// The suggested cube.
const CUBE: Rgb<u8> = Rgb([80, 200, 255]);

/// Writes [`track_picture`] to `path` as PNG, atomically.
pub fn draw_track(session: &Session, track: &SubjectTrack, path: &Path) -> Result<(), DataError> {
    save_png(&track_picture(session, track)?, path)
}

/// The middle frame of the track in every view of `session`, side by side: the whole track
/// projected as a polyline (yellow where measured, grey where filled in), the centre at that
/// frame as a red disc, and the suggested cube (side [`SubjectTrack::suggested_side`])
/// around it in blue. Views up to 200 pixels are enlarged twice, views over 640 reduced.
pub fn track_picture(session: &Session, track: &SubjectTrack) -> Result<RgbImage, DataError> {
    if track.is_empty() {
        return Err(DataError::Config(format!(
            "session {}: the track has no frames to draw",
            session.name
        )));
    }
    let frame = track.frames[track.len() / 2].min(session.frame_count.saturating_sub(1));
    let mut panels = Vec::with_capacity(session.view_count());
    for (view, camera) in session.rig.cameras().iter().enumerate() {
        let (mut panel, shown) = view_panel(&session.load_frame(view, frame)?, camera);
        draw_overlay(&mut panel, &shown, track, frame);
        panels.push(panel);
    }
    Ok(side_by_side(&panels))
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
            draw_line(image, p, q, 2, colour);
        }
    }
    if let Some(p) = track.centre_at(frame).and_then(pixel) {
        draw_disc(image, p, 5.0, Rgb([255, 255, 255]));
        draw_disc(image, p, 3.5, CENTRE);
    }
}
