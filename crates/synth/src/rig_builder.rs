//! Calibrated virtual cameras around and above the arena, framed so that the roaming area
//! fills the image, with realistic intrinsics and optional lens distortion.

use crate::arena::Arena;
use data::rng::Rng;
use data::DataError;
use geometry::{intrinsics, Camera, Distortion, Rig};
use nalgebra::{Point3, Vector3};
use std::f64::consts::TAU;

/// How to place the cameras.
#[derive(Clone, Debug, PartialEq)]
pub struct RigSpec {
    /// Number of cameras (>= 2).
    pub cameras: usize,
    /// Image size `[width, height]`.
    pub size: [u32; 2],
    /// Camera circle radius as a fraction of the arena side.
    pub distance: f64,
    /// Camera height as a fraction of the arena side.
    pub height: f64,
    /// Azimuth of the first camera, degrees.
    pub azimuth: f64,
    /// Tallest the agent gets, world units (kept in view).
    pub agent_height: f64,
    /// Add OpenCV pinhole lens distortion (barrel, small tangential).
    pub distortion: bool,
}

/// Builds the rig: cameras `cam_1..cam_M` evenly around the arena with a little jitter.
pub fn build_rig(arena: &Arena, spec: &RigSpec, rng: &mut Rng) -> Result<Rig, DataError> {
    if spec.cameras < 2 {
        return Err(DataError::setting(
            "cameras",
            format!("need at least 2 cameras, got {}", spec.cameras),
        ));
    }
    let [width, height] = spec.size;
    if width < 16 || height < 16 || width > 8192 || height > 8192 {
        return Err(DataError::setting(
            "size",
            format!("image size {width}x{height} is out of range (16 to 8192 pixels per side)"),
        ));
    }
    let fit_points = framing_points(arena, spec.agent_height);
    let cameras = (0..spec.cameras)
        .map(|i| {
            let azimuth = TAU * i as f64 / spec.cameras as f64
                + spec.azimuth.to_radians()
                + rng.range(-0.12, 0.12);
            let radius = spec.distance * arena.side * rng.range(0.95, 1.05);
            let eye = Point3::new(
                radius * azimuth.cos(),
                radius * azimuth.sin(),
                spec.height * arena.side * rng.range(0.92, 1.08),
            );
            let jitter = 0.03 * arena.roam;
            let target = Point3::new(
                rng.range(-jitter, jitter),
                rng.range(-jitter, jitter),
                0.25 * spec.agent_height,
            );
            let cx = (width as f64 - 1.0) / 2.0 + rng.range(-0.01, 0.01) * width as f64;
            let cy = (height as f64 - 1.0) / 2.0 + rng.range(-0.01, 0.01) * height as f64;
            let name = format!("cam_{}", i + 1);
            let mut camera = Camera::look_at(
                &name,
                spec.size,
                intrinsics(1.0, 1.0, cx, cy),
                eye,
                target,
                Vector3::z(),
            );
            let focal =
                fitting_focal(&camera, &fit_points, cx, cy, width, height).ok_or_else(|| {
                    let problem = format!("{name}: the roaming area is behind the camera");
                    DataError::setting("cameras", problem)
                })?;
            camera.k = intrinsics(focal, focal, cx, cy);
            if spec.distortion {
                camera.distortion = Distortion::Pinhole([
                    rng.range(-0.16, -0.08),
                    rng.range(0.01, 0.04),
                    rng.range(-0.001, 0.001),
                    rng.range(-0.001, 0.001),
                    0.0,
                ]);
            }
            Ok(camera)
        })
        .collect::<Result<Vec<_>, DataError>>()?;
    Rig::new(cameras)
        .map_err(|name| DataError::setting("cameras", format!("duplicate camera name {name}")))
}

/// Corners of the roaming square on the floor and at the agent's top height.
fn framing_points(arena: &Arena, agent_height: f64) -> Vec<Point3<f64>> {
    let h = arena.roam / 2.0 + 0.05 * arena.side;
    let mut points = Vec::new();
    for z in [0.0, agent_height] {
        for (x, y) in [(-h, -h), (-h, h), (h, -h), (h, h)] {
            points.push(Point3::new(x, y, z));
        }
    }
    points
}

/// The largest focal length (pixels) that keeps every point inside 92 % of the image.
fn fitting_focal(
    camera: &Camera,
    points: &[Point3<f64>],
    cx: f64,
    cy: f64,
    width: u32,
    height: u32,
) -> Option<f64> {
    let room_x = (cx + 0.5).min(width as f64 - 0.5 - cx) * 0.92;
    let room_y = (cy + 0.5).min(height as f64 - 0.5 - cy) * 0.92;
    points
        .iter()
        .map(|p| {
            let n = camera.normalized_of(p)?;
            Some((room_x / n.x.abs().max(1e-9)).min(room_y / n.y.abs().max(1e-9)))
        })
        .try_fold(f64::INFINITY, |best, f| f.map(|f| best.min(f)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Skeleton;

    #[test]
    fn cameras_see_the_roaming_area_inside_the_image() {
        for preset in ["rodent", "human"] {
            let skeleton = Skeleton::builtin_or_file(preset).unwrap();
            let arena = Arena::from_defaults(&skeleton.scene, None);
            let spec = RigSpec {
                cameras: 4,
                size: [160, 120],
                distance: skeleton.scene.camera_distance,
                height: skeleton.scene.camera_height,
                azimuth: skeleton.scene.camera_azimuth,
                agent_height: skeleton.scene.agent_height,
                distortion: true,
            };
            let rig = build_rig(&arena, &spec, &mut Rng::new(1)).unwrap();
            assert_eq!(rig.names(), vec!["cam_1", "cam_2", "cam_3", "cam_4"]);
            for camera in rig.cameras() {
                for p in framing_points(&arena, spec.agent_height) {
                    let px = camera.project(&p).unwrap();
                    assert!(
                        px.x > -0.5 && px.x < 159.5 && px.y > -0.5 && px.y < 119.5,
                        "{preset} {px:?}"
                    );
                }
                let eye = camera.centre();
                let inside = eye.x.abs() < arena.half() && eye.y.abs() < arena.half();
                assert_eq!(
                    inside,
                    preset == "human",
                    "{preset}: room cameras inside, arena cameras outside"
                );
                let centre = camera.project(&Point3::origin()).unwrap();
                assert!((centre.x - 80.0).abs() < 40.0 && (centre.y - 60.0).abs() < 40.0);
            }
        }
    }

    #[test]
    fn too_few_cameras_or_bad_sizes_are_rejected() {
        let skeleton = Skeleton::builtin_or_file("rodent").unwrap();
        let arena = Arena::from_defaults(&skeleton.scene, None);
        let mut spec = RigSpec {
            cameras: 1,
            size: [128, 128],
            distance: 1.0,
            height: 0.8,
            azimuth: 0.0,
            agent_height: 200.0,
            distortion: false,
        };
        assert!(build_rig(&arena, &spec, &mut Rng::new(1))
            .unwrap_err()
            .to_string()
            .contains("at least 2"));
        spec.cameras = 3;
        spec.size = [0, 128];
        assert!(build_rig(&arena, &spec, &mut Rng::new(1)).is_err());
    }
}
