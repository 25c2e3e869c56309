//! A calibration written off by a known amount (`synth --miscalibrate`): one camera turned
//! about its centre and its centre moved, in the written `calibration/calibration.toml` only.
//! The views are rendered by the true rig, which `ground-truth/calibration-true.toml` keeps,
//! so that a calibration check, a refinement or training that refines the cameras can be
//! scored against the truth.

use data::rng::Rng;
use data::DataError;
use geometry::nalgebra::Vector3;
use geometry::{Camera, Rig};
use std::str::FromStr;

/// File name of the true calibration under `ground-truth/`.
pub const TRUE_CALIBRATION: &str = "calibration-true.toml";

/// How far the written calibration of one camera is off.
#[derive(Clone, Debug, PartialEq)]
pub struct Miscalibration {
    /// The camera's name.
    pub camera: String,
    /// The angle it is turned by about its centre, degrees (about an axis drawn from the seed).
    pub rotation_deg: f64,
    /// How far its centre is moved, world units (in a direction drawn from the seed).
    pub shift: f64,
}

impl FromStr for Miscalibration {
    type Err = String;

    /// `CAMERA,DEGREES,SHIFT`, as `cam_1,1,20`.
    fn from_str(text: &str) -> Result<Miscalibration, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let number = |s: &str, what: &str| -> Result<f64, String> {
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
                _ => Err(format!("'{s}' is not a number >= 0 ({what})")),
            }
        };
        match parts.as_slice() {
            [camera, degrees, shift] if !camera.is_empty() => Ok(Miscalibration {
                camera: camera.to_string(),
                rotation_deg: number(degrees, "degrees")?,
                shift: number(shift, "shift")?,
            }),
            _ => Err(format!(
                "'{text}': give CAMERA,DEGREES,SHIFT (as cam_1,1,20: turned by 1 degree, moved by \
                 20 world units)"
            )),
        }
    }
}

/// A unit vector drawn uniformly on the sphere.
fn direction(rng: &mut Rng) -> Vector3<f64> {
    let z = rng.range(-1.0, 1.0);
    let angle = rng.range(0.0, std::f64::consts::TAU);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * angle.cos(), r * angle.sin(), z)
}

/// `rig` with the camera `off` names turned about its centre and moved as it says (axis and
/// direction drawn from `rng`); an unknown camera is refused, naming the rig's.
pub fn miscalibrated(rig: &Rig, off: &Miscalibration, rng: &mut Rng) -> Result<Rig, DataError> {
    let Some(index) = rig.index_of(&off.camera) else {
        return Err(DataError::setting(
            "miscalibrate",
            format!(
                "no camera '{}' to miscalibrate; the rig has {}",
                off.camera,
                rig.names().join(", ")
            ),
        ));
    };
    let turn = direction(rng) * off.rotation_deg.to_radians();
    let shift = direction(rng) * off.shift;
    let mut cameras: Vec<Camera> = rig.cameras().to_vec();
    cameras[index] = cameras[index].turned_and_moved(&turn, &shift);
    Ok(Rig::new(cameras).expect("the rig's names stay distinct"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::nalgebra::Point3;
    use geometry::rotation::matrix_to_rodrigues;

    fn rig() -> Rig {
        let camera = |name: &str, x: f64| {
            Camera::look_at(
                name,
                [128, 128],
                geometry::intrinsics(110.0, 110.0, 63.5, 63.5),
                Point3::new(x, -800.0, 600.0),
                Point3::origin(),
                Vector3::z(),
            )
        };
        Rig::new(vec![camera("cam_0", -300.0), camera("cam_1", 400.0)]).unwrap()
    }

    #[test]
    fn the_named_camera_is_turned_and_moved_by_the_amounts_asked_and_the_others_kept() {
        let off: Miscalibration = "cam_1, 1.5, 20".parse().unwrap();
        let (truth, mut rng) = (rig(), Rng::new(3));
        let written = miscalibrated(&truth, &off, &mut rng).unwrap();
        let (a, b) = (&truth.cameras()[1], &written.cameras()[1]);
        let turn = matrix_to_rodrigues(&(b.r * a.r.transpose()))
            .norm()
            .to_degrees();
        assert!((turn - 1.5).abs() < 1e-9, "{turn}");
        assert!(((b.centre() - a.centre()).norm() - 20.0).abs() < 1e-9);
        assert!(b.validate().is_ok());
        assert_eq!(written.cameras()[0], truth.cameras()[0]);
        let again = miscalibrated(&truth, &off, &mut Rng::new(3)).unwrap();
        assert_eq!(again, written);
    }

    #[test]
    fn bad_requests_are_refused_saying_what_to_give() {
        for bad in ["cam_1,1", "cam_1,x,2", ",1,2", "cam_1,-1,2", "cam_1,1,inf"] {
            assert!(bad.parse::<Miscalibration>().is_err(), "{bad}");
        }
        let off: Miscalibration = "cam_7,1,2".parse().unwrap();
        let refused = miscalibrated(&rig(), &off, &mut Rng::new(0))
            .unwrap_err()
            .to_string();
        assert!(
            refused.contains("cam_7") && refused.contains("cam_0, cam_1"),
            "{refused}"
        );
    }
}
