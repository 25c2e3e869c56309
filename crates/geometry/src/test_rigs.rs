//! Rigs the unit tests of several modules share.

use crate::{intrinsics, Camera, Rig};
use nalgebra::{Point3, Vector3};

/// Four 640x480 cameras on a circle of radius `distance` around the origin, half as high,
/// looking at it.
pub fn ring(distance: f64) -> Rig {
    let cameras = (0..4)
        .map(|i| {
            let angle = i as f64 * std::f64::consts::FRAC_PI_2;
            Camera::look_at(
                &format!("cam_{i}"),
                [640, 480],
                intrinsics(500.0, 500.0, 319.5, 239.5),
                Point3::new(
                    distance * angle.cos(),
                    distance * angle.sin(),
                    distance * 0.5,
                ),
                Point3::origin(),
                Vector3::z(),
            )
        })
        .collect();
    Rig::new(cameras).unwrap()
}
