//! The report's charts, drawn with plotters into RGB buffers: loss curves (one panel per
//! term), per-joint error bars, the edge-weight heat map and orthographic 3D skeleton views.
//! Text uses the Hack typeface embedded in the binary (no system fonts).

use super::ReportPageError;
use image::RgbImage;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

/// Family name the embedded font is registered under.
const FONT: &str = "sans-serif";

/// Distinct keypoint colours (Tableau 20 order), cycled when there are more keypoints.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// One loss term over the steps: `(step, value)` pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The term's name.
    pub name: String,
    /// `(step, value)`, increasing steps.
    pub points: Vec<(f64, f64)>,
}

/// Values per category for several named series (one bar each per category).
#[derive(Clone, Debug, PartialEq)]
pub struct Bars {
    /// Category names, `[C]`.
    pub categories: Vec<String>,
    /// `(series name, values [C])`.
    pub series: Vec<(String, Vec<f64>)>,
    /// What the values are.
    pub axis: String,
}

/// A heat map image and the pixel centre of each cell, `cell_centres[row][column]`.
pub struct HeatMap {
    /// The picture.
    pub image: RgbImage,
    /// Where each cell's centre lies in `image`.
    pub cell_centres: Vec<Vec<(i32, i32)>>,
}

fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The embedded TTF is valid: plotters' parser accepts it (tested).
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::HACK_REGULAR,
        );
    });
}

fn draw_error(e: impl std::error::Error + Send + Sync + 'static) -> ReportPageError {
    ReportPageError::Draw(Box::new(e))
}

/// Runs `draw` on a white `width x height` canvas and returns the picture.
fn render<T>(
    width: u32,
    height: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<T, ReportPageError>,
) -> Result<(RgbImage, T), ReportPageError> {
    register_font();
    let mut buffer = vec![255u8; width as usize * height as usize * 3];
    let result = {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        let result = draw(&root)?;
        root.present().map_err(draw_error)?;
        result
    };
    let image = RgbImage::from_raw(width, height, buffer)
        .ok_or(ReportPageError::CanvasSize { width, height })?;
    Ok((image, result))
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The finite range of `values`, widened when empty or flat.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + hi.abs()) {
        return (
            lo - 0.5 * (1.0 + lo.abs()) * 0.1,
            hi + 0.5 * (1.0 + hi.abs()) * 0.1,
        );
    }
    (lo, hi)
}

/// Loss curves, one panel per term in a grid of `columns` columns.
pub fn loss_curves(curves: &[Curve], columns: usize) -> Result<RgbImage, ReportPageError> {
    let columns = columns.max(1);
    let rows = curves.len().div_ceil(columns).max(1);
    let (width, height) = (360 * columns as u32, 240 * rows as u32);
    let (image, ()) = render(width, height, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        for (panel, curve) in root.split_evenly((rows, columns)).iter().zip(curves) {
            let (x0, x1) = range(curve.points.iter().map(|p| p.0));
            let (y0, y1) = range(curve.points.iter().map(|p| p.1));
            let pad = 0.05 * (y1 - y0);
            let mut chart = ChartBuilder::on(panel)
                .caption(&curve.name, (FONT, 18))
                .margin(10)
                .x_label_area_size(28)
                .y_label_area_size(64)
                .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style((FONT, 12))
                .light_line_style(RGBColor(235, 235, 235))
                .x_desc("step")
                .axis_desc_style((FONT, 12))
                .draw()
                .map_err(draw_error)?;
            let points = curve.points.iter().copied().filter(|p| p.1.is_finite());
            chart
                .draw_series(LineSeries::new(points, rgb(PALETTE[0]).stroke_width(2)))
                .map_err(draw_error)?;
        }
        Ok(())
    })?;
    Ok(image)
}

/// Horizontal grouped bars: one row per category, one bar per series.
pub fn bars(bars: &Bars) -> Result<RgbImage, ReportPageError> {
    let categories = bars.categories.len().max(1);
    let groups = bars.series.len().max(1);
    let height = 90 + (categories * (10 * groups + 10)).max(120) as u32;
    let top = bars
        .series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let top = if top > 0.0 { top * 1.08 } else { 1.0 };
    let (image, ()) = render(760, height, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(130)
            .build_cartesian_2d(0.0..top, 0.0..categories as f64)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_labels(6)
            .label_style((FONT, 12))
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc(bars.axis.as_str())
            .axis_desc_style((FONT, 13))
            .draw()
            .map_err(draw_error)?;
        let slot = 0.8 / groups as f64;
        for (s, (name, values)) in bars.series.iter().enumerate() {
            let colour = rgb(PALETTE[s % PALETTE.len()]);
            let rects = values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(c, &v)| {
                    let y = (categories - 1 - c) as f64 + 0.9 - slot * s as f64;
                    Rectangle::new([(0.0, y - slot), (v, y)], colour.filled())
                });
            chart
                .draw_series(rects)
                .map_err(draw_error)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT, 13))
            .draw()
            .map_err(draw_error)?;
        let style =
            TextStyle::from((FONT, 13).into_font()).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Right,
                plotters::style::text_anchor::VPos::Center,
            ));
        for (c, name) in bars.categories.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(0.0, (categories - 1 - c) as f64 + 0.5));
            root.draw(&Text::new(name.clone(), (x - 8, y), style.clone()))
                .map_err(draw_error)?;
        }
        Ok(())
    })?;
    Ok(image)
}

/// The colour of a weight `t` in [0, 1] on the heat map's ramp (white -> blue -> dark
/// navy); its luminance falls strictly as `t` grows.
pub fn heat_colour(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let stops = [
        [255.0, 255.0, 255.0],
        [66.0, 146.0, 198.0],
        [8.0, 29.0, 88.0],
    ];
    let (i, f) = if t < 0.5 {
        (0, 2.0 * t)
    } else {
        (1, 2.0 * t - 1.0)
    };
    let mix = |c: usize| (stops[i][c] + f * (stops[i + 1][c] - stops[i][c])).round() as u8;
    [mix(0), mix(1), mix(2)]
}

/// The `[K, K]` matrix `weights` as a heat map, normalized by its largest entry, the value
/// printed in each cell when there are at most 16 rows; row 0 at the top.
pub fn heat_map(weights: &[Vec<f64>]) -> Result<HeatMap, ReportPageError> {
    let k = weights.len().max(1);
    let max = weights
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let side = (36 * k as u32 + 90).clamp(260, 900);
    let (image, cell_centres) = render(side, side, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(root)
            .margin(14)
            .x_label_area_size(34)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..k as f64, 0.0..k as f64)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .draw()
            .map_err(draw_error)?;
        let cells = weights.iter().enumerate().flat_map(|(r, row)| {
            row.iter().enumerate().map(move |(c, &w)| {
                let t = if max > 0.0 { w / max } else { 0.0 };
                let y = (k - 1 - r) as f64;
                Rectangle::new(
                    [(c as f64, y), (c as f64 + 1.0, y + 1.0)],
                    rgb(heat_colour(t)).filled(),
                )
            })
        });
        chart.draw_series(cells).map_err(draw_error)?;
        let centre =
            |r: usize, c: usize| chart.backend_coord(&(c as f64 + 0.5, (k - 1 - r) as f64 + 0.5));
        let centred = |size: u32| {
            TextStyle::from((FONT, size).into_font()).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ))
        };
        for i in 0..k {
            let (x, _) = centre(k - 1, i);
            let (_, y) = centre(i, 0);
            let (_, bottom) = chart.backend_coord(&(0.0, 0.0));
            let (left, _) = chart.backend_coord(&(0.0, 0.0));
            root.draw(&Text::new(i.to_string(), (x, bottom + 14), centred(13)))
                .map_err(draw_error)?;
            root.draw(&Text::new(i.to_string(), (left - 16, y), centred(13)))
                .map_err(draw_error)?;
        }
        if k <= 16 {
            for (r, row) in weights.iter().enumerate() {
                for (c, &w) in row.iter().enumerate() {
                    if w.is_finite() && w > 0.0 {
                        let dark = max > 0.0 && w / max > 0.45;
                        let style = centred(11).color(if dark { &WHITE } else { &BLACK });
                        root.draw(&Text::new(format!("{w:.2}"), centre(r, c), style))
                            .map_err(draw_error)?;
                    }
                }
            }
        }
        Ok((0..weights.len())
            .map(|r| (0..weights[r].len()).map(|c| centre(r, c)).collect())
            .collect())
    })?;
    Ok(HeatMap {
        image,
        cell_centres,
    })
}

/// One 3D pose to show: discovered keypoints `[K]` with the skeleton's `edges`, and the
/// true joints `[J]` (either may be empty; non-finite points are skipped).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose3dView {
    /// Discovered keypoints, world units, `[K]`.
    pub keypoints: Vec<[f64; 3]>,
    /// Keypoint pairs of the skeleton with weights in (0, 1].
    pub edges: Vec<([usize; 2], f64)>,
    /// Ground-truth joints, world units, `[J]`.
    pub truth: Vec<[f64; 3]>,
}

/// The three orthographic views (top: x-y, front: x-z, side: y-z) with one common scale.
pub fn skeleton_views(pose: &Pose3dView) -> Result<RgbImage, ReportPageError> {
    let finite = |p: &&[f64; 3]| p.iter().all(|c| c.is_finite());
    let points: Vec<[f64; 3]> = pose
        .keypoints
        .iter()
        .chain(&pose.truth)
        .filter(finite)
        .copied()
        .collect();
    let axes = [
        ("top (x, y)", 0, 1),
        ("front (x, z)", 0, 2),
        ("side (y, z)", 1, 2),
    ];
    let half = (0..3)
        .map(|a| range(points.iter().map(|p| p[a])))
        .map(|(lo, hi)| 0.5 * (hi - lo))
        .fold(0.0f64, f64::max)
        * 1.15;
    let (image, ()) = render(1080, 380, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        for (panel, &(name, a, b)) in root.split_evenly((1, 3)).iter().zip(&axes) {
            let (ca, cb) = (centre(&points, a), centre(&points, b));
            let mut chart = ChartBuilder::on(panel)
                .caption(name, (FONT, 17))
                .margin(10)
                .x_label_area_size(26)
                .y_label_area_size(50)
                .build_cartesian_2d((ca - half)..(ca + half), (cb - half)..(cb + half))
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style((FONT, 11))
                .light_line_style(RGBColor(238, 238, 238))
                .draw()
                .map_err(draw_error)?;
            let plane = |p: &[f64; 3]| (p[a], p[b]);
            let truth = pose
                .truth
                .iter()
                .filter(finite)
                .map(|p| Circle::new(plane(p), 5, RGBColor(60, 60, 60).stroke_width(2)));
            chart.draw_series(truth).map_err(draw_error)?;
            for &([i, j], weight) in &pose.edges {
                if let (Some(p), Some(q)) = (pose.keypoints.get(i), pose.keypoints.get(j)) {
                    if finite(&p) && finite(&q) {
                        let width = 1 + (3.0 * weight.clamp(0.0, 1.0)).round() as u32;
                        let style = RGBColor(200, 160, 20).stroke_width(width);
                        chart
                            .draw_series(LineSeries::new([plane(p), plane(q)], style))
                            .map_err(draw_error)?;
                    }
                }
            }
            let keypoints = pose
                .keypoints
                .iter()
                .enumerate()
                .filter(|(_, p)| finite(p))
                .map(|(k, p)| Circle::new(plane(p), 4, rgb(PALETTE[k % PALETTE.len()]).filled()));
            chart.draw_series(keypoints).map_err(draw_error)?;
        }
        Ok(())
    })?;
    Ok(image)
}

/// Middle of the finite range of coordinate `axis` of `points`.
fn centre(points: &[[f64; 3]], axis: usize) -> f64 {
    let (lo, hi) = range(points.iter().map(|p| p[axis]));
    0.5 * (lo + hi)
}
