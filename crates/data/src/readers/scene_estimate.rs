//! Scene parameters for recordings that do not state them, from the recording only: ground
//! truth is never read here (it is a label; it may only score results and warn). Each value
//! comes from, in order: the user's option, the project's `[bkind3d]` section, the subject's
//! motion (a track of the label-free localiser, `bkind3d locate`), the cameras.
//! - cube centre: the middle of the motion's box, else the point closest (least squares) to
//!   every camera's optical axis;
//! - cube side: the motion box's largest side plus the subject's suggested cube (so the whole
//!   body fits wherever the centre goes), else half the width that the narrowest view sees at
//!   the distance of the nearest camera;
//! - fps: the videos'; frame gap: the layout's (the paper's 0.66 s for Rat7M, 0.4 s for
//!   Human3.6M), else a quarter of a second.

use crate::dataset::Scene;
use crate::readers::anipose_config::SceneOverrides;
use geometry::nalgebra::{Matrix3, Point3, Vector3};
use geometry::units::LengthUnit;
use geometry::Rig;

/// Frame gap when neither the project nor the layout states one, seconds.
pub(crate) const DEFAULT_FRAME_GAP_S: f64 = 0.25;

/// Where the subject moved: the box its centre covered and the side of a cube that holds the
/// whole body around that centre (from the localiser's tracks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MotionBox {
    /// Smallest corner of the box of centres, world units.
    pub min: [f64; 3],
    /// Largest corner.
    pub max: [f64; 3],
    /// Side of a cube around one centre that holds the body.
    pub body_side: f64,
}

/// What the scene is derived from.
pub(crate) struct SceneInputs<'a> {
    /// What the project's `[bkind3d]` section fixes.
    pub overrides: Option<&'a SceneOverrides>,
    /// `--cube-centre`, stronger than the project's.
    pub cube_centre: Option<[f64; 3]>,
    /// `--cube-side`, stronger than the project's.
    pub cube_side: Option<f64>,
    /// The subject's motion, when the dataset has localiser tracks.
    pub motion: Option<MotionBox>,
    /// The cameras (the first session's).
    pub rig: &'a Rig,
    /// The recording's frame rate.
    pub fps: f64,
    /// The layout's unit of length, if it has one.
    pub units: Option<LengthUnit>,
    /// The layout's frame gap, seconds, if it has one.
    pub frame_gap_s: Option<f64>,
    /// `--subject-side`, stronger than the motion's body side.
    pub subject_side: Option<f64>,
}

/// The scene of a recording (see the module notes for the order of sources).
pub(crate) fn derive(inputs: &SceneInputs) -> Scene {
    let fixed = inputs.overrides.cloned().unwrap_or_default();
    let fps = fixed.fps.unwrap_or(inputs.fps);
    let motion_centre = inputs
        .motion
        .map(|m| [0, 1, 2].map(|a| 0.5 * (m.min[a] + m.max[a])));
    let cube_centre = inputs
        .cube_centre
        .or(fixed.cube_centre)
        .or(motion_centre)
        .unwrap_or_else(|| axes_meeting_point(inputs.rig));
    let motion_side = inputs.motion.map(|m| {
        let extent = (0..3).map(|a| m.max[a] - m.min[a]).fold(0.0, f64::max);
        extent + m.body_side
    });
    let cube_side = inputs
        .cube_side
        .or(fixed.cube_side)
        .or(motion_side)
        .unwrap_or_else(|| visible_side(inputs.rig, &cube_centre));
    let gap_of_frames = |frames: usize| (fps > 0.0).then(|| frames as f64 / fps);
    Scene {
        units: fixed.units.or(inputs.units),
        fps,
        cube_centre,
        cube_side,
        frame_gap_s: fixed
            .frame_gap_s
            .or(fixed.frame_gap_frames.and_then(gap_of_frames))
            .or(inputs.frame_gap_s)
            .unwrap_or(DEFAULT_FRAME_GAP_S),
        subject_side: inputs
            .subject_side
            .or(inputs.motion.map(|m| m.body_side).filter(|s| *s > 0.0)),
    }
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

    fn inputs(rig: &Rig) -> SceneInputs<'_> {
        SceneInputs {
            overrides: None,
            cube_centre: None,
            cube_side: None,
            motion: None,
            rig,
            fps: 30.0,
            units: Some(LengthUnit::Millimetre),
            frame_gap_s: None,
            subject_side: None,
        }
    }

    #[test]
    fn the_cube_sits_where_the_camera_axes_meet_and_fits_the_views() {
        let rig = ring();
        let scene = derive(&inputs(&rig));
        for (got, want) in scene.cube_centre.iter().zip([1.0, 2.0, 0.5]) {
            assert!((got - want).abs() < 1e-9, "{:?}", scene.cube_centre);
        }
        // Distance 5, field 100 px / f 100 = 1: half of 5.
        assert!((scene.cube_side - 2.5).abs() < 1e-9);
        assert_eq!(
            (scene.frame_gap_s, scene.units),
            (DEFAULT_FRAME_GAP_S, Some(LengthUnit::Millimetre))
        );
    }

    #[test]
    fn options_then_the_project_then_the_motion_take_precedence_over_the_cameras() {
        let rig = ring();
        let motion = MotionBox {
            min: [0.0, 0.0, 0.0],
            max: [10.0, 4.0, 2.0],
            body_side: 3.0,
        };
        let moving = SceneInputs {
            motion: Some(motion),
            ..inputs(&rig)
        };
        let scene = derive(&moving);
        assert_eq!(scene.cube_centre, [5.0, 2.0, 1.0]);
        assert!((scene.cube_side - 13.0).abs() < 1e-12);
        assert_eq!(scene.subject_side, Some(3.0));
        let overrides = SceneOverrides {
            cube_side: Some(7.0),
            cube_centre: Some([1.0, 1.0, 1.0]),
            fps: Some(60.0),
            frame_gap_frames: Some(15),
            ..SceneOverrides::default()
        };
        let project = derive(&SceneInputs {
            overrides: Some(&overrides),
            ..moving
        });
        assert_eq!(
            (
                project.cube_centre,
                project.cube_side,
                project.fps,
                project.frame_gap_s
            ),
            ([1.0; 3], 7.0, 60.0, 0.25)
        );
        let user = derive(&SceneInputs {
            overrides: Some(&overrides),
            cube_centre: Some([2.0, 3.0, 4.0]),
            cube_side: Some(9.0),
            motion: Some(motion),
            frame_gap_s: Some(0.66),
            ..inputs(&rig)
        });
        assert_eq!((user.cube_centre, user.cube_side), ([2.0, 3.0, 4.0], 9.0));
        // The project's gap beats the layout's.
        assert_eq!(user.frame_gap_s, 0.25);
        let layout_gap = derive(&SceneInputs {
            frame_gap_s: Some(0.66),
            ..inputs(&rig)
        });
        assert_eq!(layout_gap.frame_gap_s, 0.66);
    }
}
