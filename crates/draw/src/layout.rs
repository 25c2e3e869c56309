//! Laying pictures out: nearest-neighbour enlargement ([`enlarge`]) and panels in rows
//! ([`grid`], [`side_by_side`]) on a background, tops and left edges aligned.

use image::{Rgb, RgbImage};

/// Where panels sit on their sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Pixels between two panels, across and down.
    pub gap: u32,
    /// Pixels around the whole.
    pub border: u32,
    /// The colour showing between and around the panels.
    pub background: [u8; 3],
}

/// `image` enlarged by the integer `factor` (nearest neighbour: source pixel `i` covers
/// `factor * i` to `factor * i + factor - 1`, whose centre is where
/// `geometry::pixel::rescale_pixel` puts it); a factor of 0 counts as 1.
///
/// ```
/// let image = image::RgbImage::from_fn(2, 1, |x, _| image::Rgb([x as u8; 3]));
/// let big = draw::enlarge(&image, 3);
/// assert_eq!(big.dimensions(), (6, 3));
/// assert_eq!(big.get_pixel(2, 2).0, [0; 3]);
/// assert_eq!(big.get_pixel(3, 0).0, [1; 3]);
/// ```
pub fn enlarge(image: &RgbImage, factor: u32) -> RgbImage {
    let factor = factor.max(1);
    RgbImage::from_fn(image.width() * factor, image.height() * factor, |x, y| {
        *image.get_pixel(x / factor, y / factor)
    })
}

/// `rows` of panels, one under the other: each row's panels left to right and top-aligned,
/// each row as tall as its tallest panel. The sheet is at least one pixel a side.
pub fn grid<R: AsRef<[RgbImage]>>(rows: &[R], layout: &Layout) -> RgbImage {
    let row_width = |row: &[RgbImage]| {
        row.iter().map(RgbImage::width).sum::<u32>()
            + layout.gap * row.len().saturating_sub(1) as u32
    };
    let row_height = |row: &[RgbImage]| row.iter().map(RgbImage::height).max().unwrap_or(0);
    let width = rows
        .iter()
        .map(|r| row_width(r.as_ref()))
        .max()
        .unwrap_or(0);
    let height = rows.iter().map(|r| row_height(r.as_ref())).sum::<u32>()
        + layout.gap * rows.len().saturating_sub(1) as u32;
    let mut sheet = RgbImage::from_pixel(
        (width + 2 * layout.border).max(1),
        (height + 2 * layout.border).max(1),
        Rgb(layout.background),
    );
    let mut y = layout.border;
    for row in rows {
        let mut x = layout.border;
        for panel in row.as_ref() {
            image::imageops::replace(&mut sheet, panel, i64::from(x), i64::from(y));
            x += panel.width() + layout.gap;
        }
        y += row_height(row.as_ref()) + layout.gap;
    }
    sheet
}

/// `panels` side by side: a [`grid`] of one row.
pub fn side_by_side(panels: &[RgbImage], layout: &Layout) -> RgbImage {
    grid(&[panels], layout)
}
