//! One camera's part of the renderer: its pixel-corner ray grid, its background, and the
//! rendering of the agent inside the screen boxes of the body parts and their shadows.

use super::body::Primitive;
use super::primitives::V3;
use super::surface::{key_light, shade_part, Backdrop};
use super::{RenderedView, AGENT_SAMPLES, BACKGROUND_SAMPLES};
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
}

impl View {
    pub(super) fn new(camera: &Camera, backdrop: &Backdrop) -> View {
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
        };
        let n = BACKGROUND_SAMPLES;
        let pixels: Vec<([u8; 3], Option<V3>)> = (0..width * height)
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
                let floor = backdrop.trace(&eye, &view.ray(x, y, 0.5, 0.5)).floor_point;
                (
                    sum.map(|s| (s / (n * n) as f32).round().clamp(0.0, 255.0) as u8),
                    floor,
                )
            })
            .collect();
        view.background = pixels.iter().flat_map(|p| p.0).collect();
        view.floor_points = pixels.iter().map(|p| p.1).collect();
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
    fn part_boxes(&self, body: &[Primitive]) -> (Vec<PixelBox>, Vec<PixelBox>) {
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

    pub(super) fn render(&self, body: &[Primitive]) -> RenderedView {
        let (boxes, shadow_boxes) = self.part_boxes(body);
        let region = boxes
            .iter()
            .chain(&shadow_boxes)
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
                    (0..body.len()).filter(|&i| in_row(&boxes[i])).collect();
                let row_shadows: Vec<usize> = (0..body.len())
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
                    let background = self.shadowed_background(x, y, body, &casters);
                    if candidates.is_empty() {
                        row[x * 3..x * 3 + 3].copy_from_slice(&background.map(|c| c.round() as u8));
                        continue;
                    }
                    let (sum, hits) = self.sample_agent(x, y, body, &candidates);
                    let misses = total - hits as f32;
                    for k in 0..3 {
                        row[x * 3 + k] = ((sum[k] + misses * background[k]) / total)
                            .round()
                            .clamp(0.0, 255.0) as u8;
                    }
                    row_coverage[x] = hits as u8;
                }
            });
        RenderedView {
            image: RgbImage::from_raw(self.width as u32, self.height as u32, image)
                .expect("image buffer size"),
            coverage,
        }
    }

    /// Background colour of a pixel, darkened by the soft shadows of the `casters` on the floor.
    fn shadowed_background(
        &self,
        x: usize,
        y: usize,
        body: &[Primitive],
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
            .map(|&c| body[c].shape.occlusion(&floor, &light))
            .fold(0.0f32, f32::max);
        colour.map(|c| c * (1.0 - 0.45 * occlusion))
    }

    /// Sum of shaded agent colours over the pixel's samples, and how many samples hit.
    fn sample_agent(
        &self,
        x: usize,
        y: usize,
        body: &[Primitive],
        candidates: &[usize],
    ) -> ([f32; 3], usize) {
        let n = AGENT_SAMPLES;
        let mut sum = [0.0f32; 3];
        let mut hits = 0;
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
                    .filter_map(|&i| body[i].shape.intersect(&self.eye, &d).map(|t| (t, i)))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((t, i)) = nearest {
                    let point = self.eye + d * t;
                    let normal = body[i].shape.normal(&point);
                    let c = shade_part(&body[i], &point, &normal, &d);
                    (0..3).for_each(|k| sum[k] += c[k]);
                    hits += 1;
                }
            }
        }
        (sum, hits)
    }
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
