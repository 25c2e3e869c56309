//! Contact sheet: a grid of every view (columns) for a few frames (rows), with the ground-truth
//! joints drawn on a last row, so a person can check a dataset at a glance.

use data::picture::PANELS;
use draw::{enlarge, grid, put, segment, Ink};
use geometry::Rig;
use image::RgbImage;
use nalgebra::Point3;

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

/// Builds the sheet: `rows[r][v]` is frame r in view v, then the overlay row if any, 4
/// pixels apart on a dark background. Views up to 200 pixels are enlarged twice.
pub fn contact_sheet(rows: &[Vec<RgbImage>], overlay: Option<Overlay<'_>>) -> RgbImage {
    let (w, h) = rows
        .first()
        .and_then(|r| r.first())
        .map_or((1, 1), |i| i.dimensions());
    let zoom = if w.max(h) <= 200 { 2 } else { 1 };
    let mut cells: Vec<Vec<RgbImage>> = rows.to_vec();
    if let Some(Overlay {
        views,
        joints,
        bones,
        rig,
    }) = overlay
    {
        let marked = views.iter().zip(rig.cameras()).map(|(image, camera)| {
            let mut marked = image.clone();
            let pixel_of = |p: &[f64; 3]| camera.project(&Point3::new(p[0], p[1], p[2]));
            for &(a, b) in bones {
                if let (Some(pa), Some(pb)) = (pixel_of(&joints[a]), pixel_of(&joints[b])) {
                    let ink = Ink::stepped([255, 230, 40]);
                    segment(&mut marked, [pa.x, pa.y], [pb.x, pb.y], 1.0, ink);
                }
            }
            for p in joints {
                if let Some(px) = pixel_of(p) {
                    let (x, y) = (px.x.round() as i64, px.y.round() as i64);
                    put(&mut marked, x, y, [255, 40, 40]);
                }
            }
            marked
        });
        cells.push(marked.collect());
    }
    for image in cells.iter_mut().flatten() {
        *image = enlarge(image, zoom);
    }
    grid(&cells, &PANELS)
}
