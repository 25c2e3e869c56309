//! A picture of a rig check for people: the first frame of every view side by side, each
//! residual drawn as a line from where the other views put the subject's centre towards
//! where this view saw it (lengthened [`MAGNIFICATION`] times), and the camera's constant
//! offset as a thick outlined line from the image centre ([`OFFSET_MAGNIFICATION`] times); green for a camera that agrees with the
//! others, red for one found off.

use crate::residuals::RigCheck;
use data::dataset::Session;
use data::picture::{view_panel, PANELS};
use data::DataError;
use draw::{disc, segment, side_by_side, Ink};
use image::RgbImage;

/// How many times longer than in the image the residuals are drawn.
pub const MAGNIFICATION: f64 = 5.0;
/// How many times longer than in the image each camera's offset is drawn.
pub const OFFSET_MAGNIFICATION: f64 = 10.0;
/// Residuals drawn per view at most (evenly chosen).
const DRAWN: usize = 150;
/// A camera that agrees with the others.
const AGREES: [u8; 3] = [70, 220, 110];
/// A camera found off.
const OFF: [u8; 3] = [255, 60, 60];

/// The picture of `check` over frame 0 of `session` (whose cameras, by rig index, are the
/// check's).
pub fn residual_picture(session: &Session, check: &RigCheck) -> Result<RgbImage, DataError> {
    let mut panels = Vec::with_capacity(session.view_count());
    for (view, camera) in session.rig.cameras().iter().enumerate() {
        let (mut panel, _) = view_panel(&session.load_frame(view, 0)?, camera);
        let scale = panel.width() as f64 / camera.width().max(1) as f64;
        // Pixel centres sit at integers in both images.
        let shown = |p: [f64; 2]| p.map(|v| (v + 0.5) * scale - 0.5);
        let colour = if check.off.contains(&view) {
            OFF
        } else {
            AGREES
        };
        let residuals = check.residuals.get(view).map_or(&[][..], Vec::as_slice);
        let every = residuals.len().div_ceil(DRAWN).max(1);
        for residual in residuals.iter().step_by(every) {
            let v = residual.vector();
            let tip = [
                residual.predicted[0] + MAGNIFICATION * v[0],
                residual.predicted[1] + MAGNIFICATION * v[1],
            ];
            segment(
                &mut panel,
                shown(residual.predicted),
                shown(tip),
                1.0,
                Ink::smooth(colour, 0.35),
            );
        }
        if let Some(summary) = check.cameras.get(view) {
            let (w, h) = (camera.width() as f64, camera.height() as f64);
            let middle = [0.5 * w - 0.5, 0.5 * h - 0.5];
            let offset = summary
                .offset_px
                .map(|v| if v.is_finite() { v } else { 0.0 });
            let tip = [
                middle[0] + OFFSET_MAGNIFICATION * offset[0],
                middle[1] + OFFSET_MAGNIFICATION * offset[1],
            ];
            segment(
                &mut panel,
                shown(middle),
                shown(tip),
                3.0,
                Ink::sharp(colour),
            );
            disc(&mut panel, shown(middle), 3.0, Ink::sharp([255, 255, 255]));
        }
        panels.push(panel);
    }
    Ok(side_by_side(&panels, &PANELS))
}
