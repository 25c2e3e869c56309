//! Multi-view camera geometry for bkind3d: one camera model (OpenCV, world -> camera),
//! one pixel <-> normalized convention, distortion, triangulation, alignment, and the
//! calibration formats labs use.
//!
//! - [`Camera`]: K, distortion, R, t and image size, with projection, rays, resizing and
//!   cropping; [`Camera::validate`] is the one camera check;
//! - [`Rig`]: the named cameras of one set-up, in natural name order;
//! - [`triangulate`](triangulate::triangulate), [`align`]: DLT triangulation, Procrustes;
//! - [`calib`]: calibration files (anipose, Pose2Sim, DANNCE, Rat7M) read into a [`Rig`];
//! - [`units`]: length units and the check that a calibration fits a scene's unit.
//!
//! Two cameras 1 m from the origin (world units: mm) image a point, which is then
//! triangulated back from its two pixels:
//!
//! ```
//! use geometry::nalgebra::{Point3, Vector3};
//! use geometry::triangulate::triangulate;
//! use geometry::{intrinsics, Camera, Rig};
//!
//! let k = intrinsics(500.0, 500.0, 319.5, 239.5);
//! let camera = |name: &str, eye: Point3<f64>| {
//!     Camera::look_at(name, [640, 480], k, eye, Point3::origin(), Vector3::z())
//! };
//! let rig = Rig::new(vec![
//!     camera("cam_2", Point3::new(0.0, -1000.0, 500.0)),
//!     camera("cam_1", Point3::new(1000.0, 0.0, 500.0)),
//! ])
//! .unwrap();
//! assert_eq!(rig.names(), ["cam_1", "cam_2"]);
//! assert!(rig.cameras().iter().all(|c| c.validate().is_ok()));
//!
//! // The point the cameras look at lands on the principal point.
//! let origin = rig.cameras()[0].project(&Point3::origin()).unwrap();
//! assert!((origin.x - 319.5).abs() < 1e-9 && (origin.y - 239.5).abs() < 1e-9);
//!
//! let point = Point3::new(40.0, -25.0, 60.0);
//! let cameras: Vec<&Camera> = rig.cameras().iter().collect();
//! let pixels: Vec<_> = cameras.iter().map(|c| c.project(&point).unwrap()).collect();
//! let back = triangulate(&cameras, &pixels, &[1.0, 1.0]).unwrap();
//! assert!((back - point).norm() < 1e-6);
//! ```

#![warn(missing_docs)]

pub mod align;
pub mod calib;
pub mod camera;
pub mod compare;
pub mod distortion;
mod error;
pub mod matv5;
pub mod pixel;
pub mod refine;
pub mod rig;
pub mod rotation;
#[cfg(test)]
mod test_rigs;
pub mod triangulate;
pub mod units;

pub use calib::CalibError;
pub use camera::{intrinsics, Camera};
pub use distortion::Distortion;
pub use error::GeometryError;
pub use nalgebra;
pub use rig::{DuplicateCamera, Rig, UnknownCamera};
