//! Multi-view camera geometry for bkind3d: one camera model (OpenCV, world -> camera),
//! one pixel <-> normalized convention, distortion, and the calibration formats labs use.

pub mod camera;
pub mod distortion;
pub mod pixel;
pub mod rig;

pub use camera::{intrinsics, Camera};
pub use distortion::Distortion;
pub use rig::Rig;
pub use nalgebra;
