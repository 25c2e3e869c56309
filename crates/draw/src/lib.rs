//! The one drawing kit of bkind3d: every picture the project draws for people (the cube and
//! track pictures of `data` and `locate`, the contact sheet of `synth`, the report page and
//! the labelled videos of `report`) draws with these functions, at pixel coordinates in the
//! OpenCV convention (pixel centres at integers).
//!
//! - [`shape`]: [`disc`], [`ring`] and [`segment`], each in an [`Ink`] (colour, opacity and
//!   [`Edge`]: sharp, smooth or stepped), [`put`] for one pixel and [`mix`] for blending;
//! - [`layout`]: [`enlarge`] (nearest neighbour), [`grid`] and [`side_by_side`] of panels;
//! - [`png`]: [`save_png`], written atomically.
//!
//! ```
//! use draw::{disc, segment, Ink};
//! use image::RgbImage;
//!
//! let mut image = RgbImage::new(16, 16);
//! segment(&mut image, [2.0, 8.0], [13.0, 8.0], 2.0, Ink::smooth([255, 230, 90], 0.9));
//! disc(&mut image, [8.0, 8.0], 3.0, Ink::sharp([200, 10, 10]));
//! assert_eq!(image.get_pixel(8, 8).0, [200, 10, 10]);
//! assert_eq!(image.get_pixel(8, 0).0, [0, 0, 0]);
//! ```

#![warn(missing_docs)]

pub mod layout;
pub mod png;
pub mod shape;

pub use layout::{enlarge, grid, side_by_side, Layout};
pub use png::{save_png, PngError};
pub use shape::{disc, mix, put, ring, segment, Edge, Ink};
