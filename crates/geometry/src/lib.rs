//! Multi-view camera geometry for bkind3d: one camera model (OpenCV, world -> camera),
//! one pixel <-> normalized convention, distortion, triangulation, alignment, and the
//! calibration formats labs use.

pub mod align;
pub mod calib;
pub mod camera;
pub mod distortion;
mod error;
pub mod matv5;
pub mod pixel;
pub mod rig;
pub mod rotation;
pub mod triangulate;
pub mod units;

pub use calib::CalibError;
pub use camera::{intrinsics, Camera};
pub use distortion::Distortion;
pub use error::GeometryError;
pub use nalgebra;
pub use rig::Rig;
