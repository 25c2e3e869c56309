//! The reconstruction cube shown over the recording: its 12 edges and centre drawn over the
//! first frame of every view (with the true joints, where the dataset has ground truth), so a
//! user sees at once whether the subject is inside; and the share of true joints outside it,
//! which `data info` and `evaluate` report as a warning. Ground truth is only drawn and
//! counted here: it never places the cube.

use crate::dataset::{Dataset, Scene};
use crate::error::DataError;
use crate::picture::{draw_cube, draw_disc, pixel_of, side_by_side, view_panel};
use geometry::Camera;
use image::{Rgb, RgbImage};

/// The cube's edges.
pub const CUBE_COLOUR: Rgb<u8> = Rgb([80, 200, 255]);
/// The cube's centre.
const CENTRE_COLOUR: Rgb<u8> = Rgb([240, 40, 40]);
/// A true joint inside the cube.
const INSIDE_COLOUR: Rgb<u8> = Rgb([60, 230, 90]);
/// A true joint outside the cube.
const OUTSIDE_COLOUR: Rgb<u8> = Rgb([255, 120, 0]);

/// The picture and where each view sits in it.
pub struct CubePicture {
    /// Every view side by side.
    pub image: RgbImage,
    /// Per view: the left edge of its panel in `image` (its top is 4 px down) and its
    /// camera resized to the panel.
    pub panels: Vec<(u32, Camera)>,
}

/// Frame `frame` of session `session` of `dataset`, every view, with the cube of `scene`
/// (its edges and centre) and the true joints of that frame (green inside the cube, orange
/// outside) drawn over it.
pub fn cube_picture(
    dataset: &Dataset,
    scene: &Scene,
    session: usize,
    frame: usize,
) -> Result<CubePicture, DataError> {
    let session = &dataset.sessions[session];
    // The picture is `data info`'s: true joints are drawn where they can be read.
    let truth: Vec<[f64; 3]> = session
        .ground_truth()
        .ok()
        .flatten()
        .and_then(|t| t.row_of_frame(frame).map(|row| t.pose(row).to_vec()))
        .unwrap_or_default();
    let mut images = Vec::with_capacity(session.view_count());
    let mut panels = Vec::with_capacity(session.view_count());
    let mut x0 = 4;
    for (view, camera) in session.rig.cameras().iter().enumerate() {
        let (mut panel, shown) = view_panel(&session.load_frame(view, frame)?, camera);
        for joint in truth.iter().filter(|p| p.iter().all(|v| v.is_finite())) {
            let colour = if inside(scene, joint) {
                INSIDE_COLOUR
            } else {
                OUTSIDE_COLOUR
            };
            if let Some(p) = pixel_of(&shown, *joint) {
                draw_disc(&mut panel, p, 2.0, colour);
            }
        }
        draw_cube(
            &mut panel,
            &shown,
            scene.cube_centre,
            scene.cube_side,
            CUBE_COLOUR,
        );
        if let Some(p) = pixel_of(&shown, scene.cube_centre) {
            draw_disc(&mut panel, p, 4.0, Rgb([255, 255, 255]));
            draw_disc(&mut panel, p, 2.5, CENTRE_COLOUR);
        }
        panels.push((x0, shown));
        x0 += panel.width() + 4;
        images.push(panel);
    }
    Ok(CubePicture {
        image: side_by_side(&images),
        panels,
    })
}

/// True when world point `p` lies in the cube of `scene`.
pub fn inside(scene: &Scene, p: &[f64; 3]) -> bool {
    (0..3).all(|k| (p[k] - scene.cube_centre[k]).abs() <= scene.cube_side / 2.0)
}

/// Over every session's ground truth: the finite true joints outside the cube of `scene`, and
/// all finite true joints (`None` without ground truth).
pub fn joints_outside(dataset: &Dataset, scene: &Scene) -> Option<(usize, usize)> {
    let mut counts = None;
    for truth in dataset
        .sessions
        .iter()
        .filter_map(|s| s.ground_truth().ok().flatten())
    {
        let (outside, all) = counts.get_or_insert((0, 0));
        for p in truth
            .positions
            .iter()
            .filter(|p| p.iter().all(|v| v.is_finite()))
        {
            *all += 1;
            *outside += usize::from(!inside(scene, p));
        }
    }
    counts
}

/// A warning when some true joints lie outside the cube of `scene` (the subject is not wholly
/// in the volume the model sees); `None` when all are inside or there is no ground truth.
pub fn outside_warning(dataset: &Dataset, scene: &Scene) -> Option<String> {
    let (outside, all) = joints_outside(dataset, scene)?;
    (outside > 0 && all > 0).then(|| {
        format!(
            "{:.1} % of the true joints ({outside} of {all}) lie outside the reconstruction cube \
             (centre [{:.1}, {:.1}, {:.1}], side {:.1}): the model cannot place keypoints there; \
             see it with `bkind3d data info DIR --picture cube.png`, then set --cube-centre / \
             --cube-side or run `bkind3d locate` (ground truth is only counted here, never used to \
             place the cube)",
            100.0 * outside as f64 / all as f64,
            scene.cube_centre[0],
            scene.cube_centre[1],
            scene.cube_centre[2],
            scene.cube_side
        )
    })
}
