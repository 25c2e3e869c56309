//! One camera's part of the renderer: its pixel-corner ray grid, its background, and the
//! rendering of the agent and the other solids inside the screen boxes of the parts, their
//! shadows and their mirror images in the walls.

use super::body::Primitive;
use super::primitives::V3;
use super::surface::{key_light, shade_part, Backdrop, WallHit};
use super::{Appearance, FrameScene, RenderedView, AGENT_SAMPLES, BACKGROUND_SAMPLES};
use geometry::Camera;
use image::RgbImage;
use nalgebra::{Point2, Point3};
use rayon::prelude::*;

/// Inclusive-exclusive pixel box `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PixelBox {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl PixelBox {
    fn union(self, other: PixelBox) -> PixelBox {
        if self.is_empty() {
            return other;
        }
        if other.is_empty() {
            return self;
        }
        PixelBox {
            x0: self.x0.min(other.x0),
            x1: self.x1.max(other.x1),
            y0: self.y0.min(other.y0),
            y1: self.y1.max(other.y1),
        }
    }

    fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }
}

const EMPTY: PixelBox = PixelBox {
    x0: 0,
    x1: 0,
    y0: 0,
    y1: 0,
};

pub(super) struct View {
    camera: Camera,
    width: usize,
    height: usize,
    eye: V3,
    /// World ray directions through pixel corners, `(height + 1) x (width + 1)`, row-major.
    corners: Vec<V3>,
    /// Background RGB, `height x width x 3`.
    background: Vec<u8>,
    /// Arena floor point seen through each pixel centre, if the floor is what it sees.
    floor_points: Vec<Option<V3>>,
    /// The wall seen through each pixel centre, if a wall is what it sees (kept only when the
    /// walls reflect).
    wall_hits: Vec<Option<WallHit>>,
    /// The walls, for mirror images.
    backdrop: Backdrop,
    appearance: Appearance,
}

impl View {
    pub(super) fn new(camera: &Camera, backdrop: &Backdrop, appearance: &Appearance) -> View {
        let (width, height) = (camera.width() as usize, camera.height() as usize);
        let corners: Vec<V3> = (0..=height)
            .into_par_iter()
            .flat_map_iter(|y| {
                (0..=width).map(move |x| {
                    let (_, d) = camera.ray(&Point2::new(x as f64 - 0.5, y as f64 - 0.5));
                    d.cast::<f32>()
                })
            })
            .collect();
        let centre = camera.centre();
        let eye = V3::new(centre.x as f32, centre.y as f32, centre.z as f32);
        let mut view = View {
            camera: camera.clone(),
            width,
            height,
            eye,
            corners,
            background: Vec::new(),
            floor_points: Vec::new(),
            wall_hits: Vec::new(),
            backdrop: backdrop.clone(),
            appearance: *appearance,
        };
        let n = BACKGROUND_SAMPLES;
        type Pixel = ([u8; 3], Option<V3>, Option<WallHit>);
        let pixels: Vec<Pixel> = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let (x, y) = (i % width, i / width);
                let mut sum = [0.0f32; 3];
                for sy in 0..n {
                    for sx in 0..n {
                        let d = view.ray(
                            x,
                            y,
                            (sx as f32 + 0.5) / n as f32,
                            (sy as f32 + 0.5) / n as f32,
                        );
                        let c = backdrop.trace(&eye, &d).colour;
                        (0..3).for_each(|k| sum[k] += c[k]);
                    }
                }
                let centre = backdrop.trace(&eye, &view.ray(x, y, 0.5, 0.5));
                (
                    sum.map(|s| (s / (n * n) as f32).round().clamp(0.0, 255.0) as u8),
                    centre.floor_point,
                    centre.wall,
                )
            })
            .collect();
        view.background = pixels.iter().flat_map(|p| p.0).collect();
        view.floor_points = pixels.iter().map(|p| p.1).collect();
        if appearance.reflections > 0.0 {
            view.wall_hits = pixels.iter().map(|p| p.2).collect();
        }
        view
    }

    /// Unit ray direction at fraction (`fx`, `fy`) inside pixel (`x`, `y`) (bilinear in the
    /// corner grid; 0.5, 0.5 is the pixel centre).
    fn ray(&self, x: usize, y: usize, fx: f32, fy: f32) -> V3 {
        let stride = self.width + 1;
        let c = |dx: usize, dy: usize| self.corners[(y + dy) * stride + x + dx];
        let top = c(0, 0) * (1.0 - fx) + c(1, 0) * fx;
        let bottom = c(0, 1) * (1.0 - fx) + c(1, 1) * fx;
        (top * (1.0 - fy) + bottom * fy).normalize()
    }

    pub(super) fn background_image(&self) -> RgbImage {
        RgbImage::from_raw(
            self.width as u32,
            self.height as u32,
            self.background.clone(),
        )
        .expect("background buffer has width * height * 3 bytes")
    }

    /// Screen box of world points (distorted projection), padded; the whole image when a
    /// point is behind the camera.
    fn screen_box(&self, points: &[Point3<f64>]) -> PixelBox {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            let Some(px) = self.camera.project(p) else {
                return PixelBox {
                    x0: 0,
                    x1: self.width,
                    y0: 0,
                    y1: self.height,
                };
            };
            lo = [lo[0].min(px.x), lo[1].min(px.y)];
            hi = [hi[0].max(px.x), hi[1].max(px.y)];
        }
        let clip = |v: f64, extent: usize| v.clamp(0.0, extent as f64) as usize;
        PixelBox {
            x0: clip((lo[0] - 1.5).floor(), self.width),
            x1: clip((hi[0] + 2.5).ceil(), self.width),
            y0: clip((lo[1] - 1.5).floor(), self.height),
            y1: clip((hi[1] + 2.5).ceil(), self.height),
        }
    }

    /// Screen boxes of every part and of its shadow on the floor (lit from [`key_light`]).
    fn part_boxes(&self, body: &[&Primitive]) -> (Vec<PixelBox>, Vec<PixelBox>) {
        let light = key_light();
        let to_f64 = |c: &V3| Point3::new(c.x as f64, c.y as f64, c.z as f64);
        body.iter()
            .map(|part| {
                let (lo, hi) = part.shape.bounds();
                let corners = box_corners(&lo, &hi);
                let margin = 0.5 * (hi - lo).max();
                let mut shadow = Vec::with_capacity(16);
                for c in &corners {
                    let s = c - light * (c.z / light.z);
                    for d in [-margin, margin] {
                        shadow.push(Point3::new((s.x + d) as f64, (s.y + d) as f64, 0.0));
                    }
                }
                (
                    self.screen_box(&corners.map(|c| to_f64(&c))),
                    self.screen_box(&shadow),
                )
            })
            .unzip()
    }

    /// Screen boxes of the mirror images of `body` in each wall (empty without reflections).
    fn reflection_boxes(&self, body: &[Primitive]) -> [PixelBox; 4] {
        if self.wall_hits.is_empty() || body.is_empty() {
            return [EMPTY; 4];
        }
        let to_f64 = |c: &V3| Point3::new(c.x as f64, c.y as f64, c.z as f64);
        std::array::from_fn(|wall| {
            let mirrored: Vec<Point3<f64>> = body
                .iter()
                .flat_map(|part| {
                    let (lo, hi) = part.shape.bounds();
                    box_corners(&lo, &hi)
                })
                .map(|c| to_f64(&self.backdrop.mirror(wall as u8, &c)))
                .collect();
            self.screen_box(&mirrored)
        })
    }

    pub(super) fn render(&self, scene: &FrameScene) -> RenderedView {
        let parts: Vec<&Primitive> = scene.body.iter().chain(scene.extras).collect();
        let agent_parts = scene.body.len();
        let (boxes, shadow_boxes) = self.part_boxes(&parts);
        let mirrors = self.reflection_boxes(scene.body);
        let region = boxes
            .iter()
            .chain(&shadow_boxes)
            .chain(&mirrors)
            .fold(EMPTY, |acc, b| acc.union(*b));
        let mut image = self.background.clone();
        let mut coverage = vec![0u8; self.width * self.height];
        let row_bytes = self.width * 3;
        let total = (AGENT_SAMPLES * AGENT_SAMPLES) as f32;
        image
            .par_chunks_mut(row_bytes)
            .zip(coverage.par_chunks_mut(self.width))
            .enumerate()
            .filter(|(y, _)| *y >= region.y0 && *y < region.y1)
            .for_each(|(y, (row, row_coverage))| {
                let in_row = |b: &PixelBox| b.y0 <= y && y < b.y1;
                let row_parts: Vec<usize> =
                    (0..parts.len()).filter(|&i| in_row(&boxes[i])).collect();
                let row_shadows: Vec<usize> = (0..parts.len())
                    .filter(|&i| in_row(&shadow_boxes[i]))
                    .collect();
                let mut candidates = Vec::with_capacity(row_parts.len());
                let mut casters = Vec::with_capacity(row_shadows.len());
                for x in region.x0..region.x1 {
                    let in_column = |b: &PixelBox| b.x0 <= x && x < b.x1;
                    candidates.clear();
                    candidates.extend(row_parts.iter().copied().filter(|&i| in_column(&boxes[i])));
                    casters.clear();
                    casters.extend(
                        row_shadows
                            .iter()
                            .copied()
                            .filter(|&i| in_column(&shadow_boxes[i])),
                    );
                    let mut background = self.shadowed_background(x, y, &parts, &casters);
                    self.reflect(x, y, scene.body, &mirrors, &mut background);
                    if candidates.is_empty() {
                        row[x * 3..x * 3 + 3].copy_from_slice(&background.map(|c| c.round() as u8));
                        continue;
                    }
                    let samples = self.sample_parts(x, y, &parts, &candidates, agent_parts);
                    let misses = total - samples.hits as f32;
                    for k in 0..3 {
                        row[x * 3 + k] = ((samples.colour[k] + misses * background[k]) / total)
                            .round()
                            .clamp(0.0, 255.0) as u8;
                    }
                    row_coverage[x] = samples.agent_hits as u8;
                }
            });
        RenderedView {
            image: RgbImage::from_raw(self.width as u32, self.height as u32, image)
                .expect("image buffer size"),
            coverage,
        }
    }

    /// Blends the agent's mirror image into a pixel that sees a wall inside its mirror box.
    fn reflect(
        &self,
        x: usize,
        y: usize,
        body: &[Primitive],
        mirrors: &[PixelBox; 4],
        colour: &mut [f32; 3],
    ) {
        let Some(Some(hit)) = self.wall_hits.get(y * self.width + x) else {
            return;
        };
        let mirror = mirrors[usize::from(hit.wall)];
        if !(mirror.x0 <= x && x < mirror.x1 && mirror.y0 <= y && y < mirror.y1) {
            return;
        }
        let nearest = body
            .iter()
            .filter_map(|part| {
                part.shape
                    .intersect(&hit.point, &hit.reflected)
                    .map(|t| (t, part))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((t, part)) = nearest {
            let point = hit.point + hit.reflected * t;
            let shaded = shade_part(part, &point, &part.shape.normal(&point), &hit.reflected);
            let r = self.appearance.reflections;
            for k in 0..3 {
                colour[k] = (1.0 - r) * colour[k] + r * shaded[k];
            }
        }
    }

    /// Background colour of a pixel, darkened by the soft shadows of the `casters` on the floor
    /// (grey, or with a colour cast: red dimmed most, blue least).
    fn shadowed_background(
        &self,
        x: usize,
        y: usize,
        parts: &[&Primitive],
        casters: &[usize],
    ) -> [f32; 3] {
        let i = y * self.width + x;
        let colour = [0, 1, 2].map(|k| self.background[i * 3 + k] as f32);
        let Some(floor) = self.floor_points[i].filter(|_| !casters.is_empty()) else {
            return colour;
        };
        let light = key_light();
        let occlusion = casters
            .iter()
            .map(|&c| parts[c].shape.occlusion(&floor, &light))
            .fold(0.0f32, f32::max);
        let tint = self.appearance.shadow_tint;
        let strength = [0.45 * (1.0 + 0.3 * tint), 0.45, 0.45 * (1.0 - 0.5 * tint)];
        [0, 1, 2].map(|k| colour[k] * (1.0 - strength[k] * occlusion))
    }

    /// The shaded colours of the pixel's samples that hit a part, how many hit, and how many
    /// of those hit the agent (the parts before `agent_parts`).
    fn sample_parts(
        &self,
        x: usize,
        y: usize,
        parts: &[&Primitive],
        candidates: &[usize],
        agent_parts: usize,
    ) -> Samples {
        let n = AGENT_SAMPLES;
        let mut samples = Samples {
            colour: [0.0; 3],
            hits: 0,
            agent_hits: 0,
        };
        for sy in 0..n {
            for sx in 0..n {
                let d = self.ray(
                    x,
                    y,
                    (sx as f32 + 0.5) / n as f32,
                    (sy as f32 + 0.5) / n as f32,
                );
                let nearest = candidates
                    .iter()
                    .filter_map(|&i| parts[i].shape.intersect(&self.eye, &d).map(|t| (t, i)))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((t, i)) = nearest {
                    let point = self.eye + d * t;
                    let normal = parts[i].shape.normal(&point);
                    let c = shade_part(parts[i], &point, &normal, &d);
                    (0..3).for_each(|k| samples.colour[k] += c[k]);
                    samples.hits += 1;
                    samples.agent_hits += usize::from(i < agent_parts);
                }
            }
        }
        samples
    }
}

/// What the samples of one pixel hit.
struct Samples {
    /// Sum of the shaded colours of the samples that hit a part.
    colour: [f32; 3],
    /// Samples that hit a part.
    hits: usize,
    /// Samples whose nearest hit is the agent.
    agent_hits: usize,
}

fn box_corners(lo: &V3, hi: &V3) -> [V3; 8] {
    std::array::from_fn(|i| {
        V3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}
