//! The cube picture: its corners land where the geometry crate projects them, on every view;
//! true joints outside a cube are counted and warned about.

mod common;

use common::synth;
use data::cube::{cube_picture, joints_outside, outside_warning, CUBE_COLOUR};
use data::picture::{cube_corners, pixel_of};
use data::Dataset;

#[test]
fn the_cube_corners_are_drawn_where_the_cameras_project_them() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("data");
    synth(&root, 6, true, false);
    let dataset = Dataset::open(&root).unwrap();
    let mut scene = dataset.scene.clone();
    scene.cube_side = 300.0;
    scene.cube_centre = [30.0, -20.0, 150.0];
    let picture = cube_picture(&dataset, &scene, 0, 0).unwrap();
    assert_eq!(picture.panels.len(), dataset.sessions[0].view_count());
    let mut checked = 0;
    for (view, (x0, shown)) in picture.panels.iter().enumerate() {
        // The panel's camera is the session's camera resized to the panel.
        let camera = &dataset.sessions[0].rig.cameras()[view];
        assert_eq!(shown, &camera.resized(shown.size[0], shown.size[1]));
        let centre = pixel_of(shown, scene.cube_centre);
        for corner in cube_corners(scene.cube_centre, scene.cube_side) {
            let Some([u, v]) = pixel_of(shown, corner) else {
                continue;
            };
            // The centre's disc is drawn last and may cover a corner seen end-on.
            if centre.is_some_and(|[cu, cv]| (cu - u).hypot(cv - v) < 6.0) {
                continue;
            }
            let (x, y) = (u.floor(), v.floor());
            if x < 0.0 || y < 0.0 || x >= shown.size[0] as f64 || y >= shown.size[1] as f64 {
                continue;
            }
            let pixel = picture.image.get_pixel(x0 + x as u32, 4 + y as u32);
            assert_eq!(
                pixel, &CUBE_COLOUR,
                "view {view}, corner {corner:?} at ({u}, {v})"
            );
            checked += 1;
        }
    }
    assert!(checked >= 8, "only {checked} corners fell inside the views");
}

#[test]
fn true_joints_outside_the_cube_are_counted_and_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("data");
    synth(&root, 6, true, false);
    let dataset = Dataset::open(&root).unwrap();
    let scene = dataset.scene.clone();
    let (outside, all) = joints_outside(&dataset, &scene).unwrap();
    assert!(
        all > 0 && outside == 0,
        "{outside} of {all} outside the arena's cube"
    );
    assert!(outside_warning(&dataset, &scene).is_none());
    let mut small = scene.clone();
    small.cube_side = 1.0;
    let (outside, all) = joints_outside(&dataset, &small).unwrap();
    assert_eq!(outside, all);
    let warning = outside_warning(&dataset, &small).unwrap();
    assert!(warning.contains("100.0 % of the true joints"), "{warning}");
}
