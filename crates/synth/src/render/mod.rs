//! CPU renderer of the agent over the static scene in every view: per-pixel ray casting
//! through each camera's exact (distorted) pixel rays, nearest hit per sample (a per-sample
//! depth test), supersampled edges, soft contact shadows, rayon over views and rows.

pub mod body;
pub mod primitives;
pub mod surface;
mod view;

use crate::arena::Arena;
use body::Primitive;
use geometry::Rig;
use image::RgbImage;
use rayon::prelude::*;
use surface::Backdrop;
use view::View;

/// Agent samples per pixel along each axis (3 -> 9 samples per pixel).
pub const AGENT_SAMPLES: usize = 3;
/// Background samples per pixel along each axis (rendered once per camera).
pub const BACKGROUND_SAMPLES: usize = 4;

/// One rendered view: the image and, per pixel, how many of the agent samples hit the agent
/// (`0..=AGENT_SAMPLES^2`; > 0 is the agent's silhouette).
pub struct RenderedView {
    /// The rendered image.
    pub image: RgbImage,
    /// Row-major, one entry per pixel: agent samples that hit the agent.
    pub coverage: Vec<u8>,
}

/// Renders a fixed scene from a fixed rig; per-camera rays and backgrounds are computed once.
pub struct Renderer {
    views: Vec<View>,
}

impl Renderer {
    /// Precomputes every camera's pixel rays and background image.
    pub fn new(rig: &Rig, arena: &Arena) -> Renderer {
        let backdrop = Backdrop::new(arena);
        let views = rig
            .cameras()
            .par_iter()
            .map(|c| View::new(c, &backdrop))
            .collect();
        Renderer { views }
    }

    /// Number of views.
    pub fn view_count(&self) -> usize {
        self.views.len()
    }

    /// The agent `body` in every view, in rig order.
    pub fn render(&self, body: &[Primitive]) -> Vec<RgbImage> {
        self.render_with_coverage(body)
            .into_iter()
            .map(|v| v.image)
            .collect()
    }

    /// As [`Renderer::render`], with the agent's per-pixel sample coverage.
    pub fn render_with_coverage(&self, body: &[Primitive]) -> Vec<RenderedView> {
        self.views
            .par_iter()
            .map(|view| view.render(body))
            .collect()
    }

    /// The empty scene seen by view `index`.
    pub fn background(&self, index: usize) -> RgbImage {
        self.views[index].background_image()
    }
}
