//! CPU renderer of the agent over the static scene in every view: per-pixel ray casting
//! through each camera's exact (distorted) pixel rays, nearest hit per sample (a per-sample
//! depth test), supersampled edges, soft contact shadows (grey or tinted), other solids that
//! are not the agent (distractors), mirror images of the agent in the walls, rayon over views
//! and rows.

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

/// How the static scene looks beyond its geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Appearance {
    /// Reflectance of the walls' inner faces, [0, 1): the agent's mirror image in them.
    pub reflections: f32,
    /// Colour cast of shadows, [0, 1]: 0 grey, 1 bluish (red dimmed most, blue least).
    pub shadow_tint: f32,
}

/// What one frame shows besides the static scene.
#[derive(Clone, Copy, Debug)]
pub struct FrameScene<'a> {
    /// The agent's body parts: its silhouette is the coverage.
    pub body: &'a [Primitive],
    /// Other solids (distractors): they hide and are hidden, cast shadows, and are not the
    /// agent.
    pub extras: &'a [Primitive],
}

/// Renders a fixed scene from a fixed rig; per-camera rays and backgrounds are computed once.
pub struct Renderer {
    views: Vec<View>,
}

impl Renderer {
    /// Precomputes every camera's pixel rays and background image (grey shadows, walls that
    /// do not reflect).
    pub fn new(rig: &Rig, arena: &Arena) -> Renderer {
        Renderer::with_appearance(rig, arena, &Appearance::default())
    }

    /// [`Renderer::new`] with the given appearance.
    pub fn with_appearance(rig: &Rig, arena: &Arena, appearance: &Appearance) -> Renderer {
        let backdrop = Backdrop::new(arena);
        let views = rig
            .cameras()
            .par_iter()
            .map(|c| View::new(c, &backdrop, appearance))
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
        self.render_scene(&FrameScene { body, extras: &[] })
    }

    /// The agent and the other solids of `scene` in every view, with the agent's coverage.
    pub fn render_scene(&self, scene: &FrameScene) -> Vec<RenderedView> {
        self.views
            .par_iter()
            .map(|view| view.render(scene))
            .collect()
    }

    /// The empty scene seen by view `index`.
    pub fn background(&self, index: usize) -> RgbImage {
        self.views[index].background_image()
    }
}
