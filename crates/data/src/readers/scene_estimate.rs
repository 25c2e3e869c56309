//! Scene parameters for recordings that do not state them. Each value comes from, in order:
//! the user's option, the project's `[bkind3d]` section, the ground truth, the cameras.
//! - cube centre: the middle of the ground truth's 1st..99th percentile box, else the point
//!   closest (least squares) to every camera's optical axis;
//! - cube side: 1.2 x the largest side of that box, else half the width that the narrowest
//!   view sees at the distance of the nearest camera;
//! - fps: the videos'; frame gap: a quarter of a second (at least one frame).

use crate::dataset::Scene;
use crate::readers::anipose_config::SceneOverrides;
use geometry::nalgebra::{Matrix3, Point3, Vector3};
use geometry::Rig;
use pose::PoseSequence;

/// What the scene is derived from.
pub(crate) struct SceneInputs<'a> {
    pub overrides: Option<&'a SceneOverrides>,
    /// `--cube-side`-like option, stronger than the project's.
    pub cube_side: Option<f64>,
    pub rig: &'a Rig,
    pub fps: f64,
    pub units: &'a str,
    pub truths: Vec<&'a PoseSequence>,
}

/// The scene of a recording (see the module notes for the order of sources).
pub(crate) fn derive(inputs: &SceneInputs) -> Scene {
    let fixed = inputs.overrides.cloned().unwrap_or_default();
    let truth_box = truth_box(&inputs.truths);
    let fps = fixed.fps.unwrap_or(inputs.fps);
    let cube_centre = fixed
        .cube_centre
        .or(truth_box.map(|(c, _)| c))
        .unwrap_or_else(|| axes_meeting_point(inputs.rig));
    let cube_side = inputs
        .cube_side
        .or(fixed.cube_side)
        .or(truth_box.map(|(_, s)| s))
        .unwrap_or_else(|| visible_side(inputs.rig, &cube_centre));
    Scene {
        units: fixed.units.unwrap_or_else(|| inputs.units.to_string()),
        fps,
        cube_centre,
        cube_side,
        frame_gap: fixed
            .frame_gap_frames
            .unwrap_or_else(|| ((fps / 4.0).round() as usize).max(1)),
    }
}

/// Centre and 1.2 x largest side of the 1st..99th percentile box of the finite positions.
fn truth_box(truths: &[&PoseSequence]) -> Option<([f64; 3], f64)> {
    let mut axes: [Vec<f64>; 3] = Default::default();
    for p in truths.iter().flat_map(|t| &t.positions) {
        if p.iter().all(|v| v.is_finite()) {
            for (axis, v) in axes.iter_mut().zip(p) {
                axis.push(*v);
            }
        }
    }
    if axes[0].is_empty() {
        return None;
    }
    let mut centre = [0.0; 3];
    let mut side: f64 = 0.0;
    for (c, axis) in centre.iter_mut().zip(axes.iter_mut()) {
        axis.sort_by(f64::total_cmp);
        let at = |q: f64| axis[((axis.len() - 1) as f64 * q).round() as usize];
        let (low, high) = (at(0.01), at(0.99));
        *c = 0.5 * (low + high);
        side = side.max(high - low);
    }
    (side > 0.0).then_some((centre, 1.2 * side))
}

/// The point closest to every optical axis (mean camera centre when the axes are parallel).
fn axes_meeting_point(rig: &Rig) -> [f64; 3] {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    let mut centres = Vector3::zeros();
    for camera in rig.cameras() {
        let d = (camera.r.transpose() * Vector3::z()).normalize();
        let projector = Matrix3::identity() - d * d.transpose();
        let c = camera.centre().coords;
        a += projector;
        b += projector * c;
        centres += c;
    }
    let point = a
        .try_inverse()
        .filter(|_| a.determinant().abs() > 1e-9)
        .map(|inverse| inverse * b)
        .unwrap_or(centres / rig.len().max(1) as f64);
    [point.x, point.y, point.z]
}

/// Half the width the narrowest view sees at the nearest camera's distance from `centre`.
fn visible_side(rig: &Rig, centre: &[f64; 3]) -> f64 {
    let centre = Point3::from(*centre);
    let distance = rig
        .cameras()
        .iter()
        .map(|c| (c.centre() - centre).norm())
        .fold(f64::INFINITY, f64::min);
    let field = rig
        .cameras()
        .iter()
        .map(|c| (c.size[0] as f64 / c.k[(0, 0)]).min(c.size[1] as f64 / c.k[(1, 1)]))
        .fold(f64::INFINITY, f64::min);
    0.5 * distance * field
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::{intrinsics, Camera};

    fn ring() -> Rig {
        let k = intrinsics(100.0, 100.0, 50.0, 50.0);
        let target = Point3::new(1.0, 2.0, 0.5);
        let cameras = (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2;
                let eye = target + Vector3::new(4.0 * a.cos(), 4.0 * a.sin(), 3.0);
                Camera::look_at(
                    &format!("cam_{i}"),
                    [100, 100],
                    k,
                    eye,
                    target,
                    Vector3::z(),
                )
            })
            .collect();
        Rig::new(cameras).unwrap()
    }

    #[test]
    fn the_cube_sits_where_the_camera_axes_meet_and_fits_the_views() {
        let rig = ring();
        let scene = derive(&SceneInputs {
            overrides: None,
            cube_side: None,
            rig: &rig,
            fps: 30.0,
            units: "mm",
            truths: vec![],
        });
        for (got, want) in scene.cube_centre.iter().zip([1.0, 2.0, 0.5]) {
            assert!((got - want).abs() < 1e-9, "{:?}", scene.cube_centre);
        }
        // Distance 5, field 100 px / f 100 = 1: half of 5.
        assert!((scene.cube_side - 2.5).abs() < 1e-9);
        assert_eq!((scene.frame_gap, scene.units.as_str()), (8, "mm"));
    }

    #[test]
    fn ground_truth_and_options_take_precedence_over_the_cameras() {
        let rig = ring();
        let truth = PoseSequence {
            joint_names: vec!["a".into(), "b".into(), "c".into()],
            frames: vec![0],
            positions: vec![[0.0, 0.0, 0.0], [10.0, 4.0, f64::NAN], [10.0, 4.0, 2.0]],
        };
        let inputs = SceneInputs {
            overrides: None,
            cube_side: None,
            rig: &rig,
            fps: 120.0,
            units: "mm",
            truths: vec![&truth],
        };
        let scene = derive(&inputs);
        assert_eq!(scene.cube_centre, [5.0, 2.0, 1.0]);
        assert!((scene.cube_side - 12.0).abs() < 1e-12);
        let overrides = SceneOverrides {
            cube_side: Some(7.0),
            fps: Some(60.0),
            ..SceneOverrides::default()
        };
        let fixed = derive(&SceneInputs {
            overrides: Some(&overrides),
            cube_side: Some(9.0),
            ..inputs
        });
        assert_eq!(
            (fixed.cube_side, fixed.fps, fixed.frame_gap),
            (9.0, 60.0, 15)
        );
    }
}
