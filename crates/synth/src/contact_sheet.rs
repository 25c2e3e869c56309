//! Contact sheet: a grid of every view (columns) for a few frames (rows), with the ground-truth
//! joints drawn on a last row, so a person can check a dataset at a glance.

use data::picture::{draw_line, put};
use geometry::Rig;
use image::{Rgb, RgbImage};
use nalgebra::Point3;

/// Gap between cells, pixels.
const GAP: u32 = 4;

/// The true joints of one frame, drawn over its views on the sheet's last row.
pub struct Overlay<'a> {
    /// The frame in every view.
    pub views: &'a [RgbImage],
    /// World joint positions.
    pub joints: &'a [[f64; 3]],
    /// Bones as (parent, child) joint indices.
    pub bones: &'a [(usize, usize)],
    /// The cameras that project the joints into the views.
    pub rig: &'a Rig,
}

/// Builds the sheet: `rows[r][v]` is frame r in view v, then the overlay row if any.
/// Views up to 200 pixels are enlarged twice.
pub fn contact_sheet(rows: &[Vec<RgbImage>], overlay: Option<Overlay<'_>>) -> RgbImage {
    let views = rows.first().map_or(0, Vec::len).max(1);
    let (w, h) = rows
        .first()
        .and_then(|r| r.first())
        .map_or((1, 1), |i| i.dimensions());
    let zoom = if w.max(h) <= 200 { 2 } else { 1 };
    let (cw, ch) = (w * zoom, h * zoom);
    let row_count = rows.len() as u32 + u32::from(overlay.is_some());
    let mut sheet = RgbImage::from_pixel(
        views as u32 * (cw + GAP) + GAP,
        row_count * (ch + GAP) + GAP,
        Rgb([24, 24, 24]),
    );
    let mut place = |image: &RgbImage, row: u32, column: u32| {
        for (x, y, p) in image.enumerate_pixels() {
            for (dy, dx) in (0..zoom).flat_map(|dy| (0..zoom).map(move |dx| (dy, dx))) {
                sheet.put_pixel(
                    GAP + column * (cw + GAP) + x * zoom + dx,
                    GAP + row * (ch + GAP) + y * zoom + dy,
                    *p,
                );
            }
        }
    };
    for (r, row) in rows.iter().enumerate() {
        for (v, image) in row.iter().enumerate() {
            place(image, r as u32, v as u32);
        }
    }
    if let Some(Overlay {
        views: images,
        joints,
        bones,
        rig,
    }) = overlay
    {
        for (v, (image, camera)) in images.iter().zip(rig.cameras()).enumerate() {
            let mut marked = image.clone();
            let pixel_of = |p: &[f64; 3]| camera.project(&Point3::new(p[0], p[1], p[2]));
            for &(a, b) in bones {
                if let (Some(pa), Some(pb)) = (pixel_of(&joints[a]), pixel_of(&joints[b])) {
                    draw_line(
                        &mut marked,
                        [pa.x, pa.y],
                        [pb.x, pb.y],
                        1,
                        Rgb([255, 230, 40]),
                    );
                }
            }
            for p in joints {
                if let Some(px) = pixel_of(p) {
                    put(
                        &mut marked,
                        px.x.round() as i64,
                        px.y.round() as i64,
                        Rgb([255, 40, 40]),
                    );
                }
            }
            place(&marked, rows.len() as u32, v as u32);
        }
    }
    sheet
}
