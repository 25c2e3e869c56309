//! The report page: loss curves, keypoints and skeleton over every camera next
//! to the true joints, orthographic 3D views, the edge-weight heat map, per-joint errors and
//! the metrics table, the label-free quality figures, as PNGs and one self-contained HTML
//! page, written atomically.

pub mod html;
pub mod overlay;
pub mod plots;
pub mod quality_section;

use eval::evaluation::{CENTROID_ROW, MODEL_ROW};
use eval::Evaluation;
use html::{Figure, Page, Section};
use image::RgbImage;
use overlay::ViewOverlay;
use plots::{Bars, Curve, Pose3dView};
use std::path::{Path, PathBuf};

/// A report page that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportPageError {
    /// The file system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A PNG that could not be encoded or written.
    #[error(transparent)]
    Png(#[from] draw::PngError),
    /// Plotting failed.
    #[error("drawing a chart: {0}")]
    Draw(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A chart's pixels do not fill its canvas.
    #[error("drawing a chart: the pixels do not fill a {width}x{height} canvas")]
    CanvasSize {
        /// The canvas width, pixels.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The output folder is not one the report may replace.
    #[error(transparent)]
    Output(#[from] files::OutputError),
    /// The folder could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ReportPageError + '_ {
    move |source| ReportPageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One frame set drawn over every camera.
#[derive(Clone, Debug)]
pub struct FrameSet {
    /// E.g. `session s3, frame 12`.
    pub caption: String,
    /// Every camera, rig order.
    pub views: Vec<ViewOverlay>,
}

/// What the page shows; every part is optional.
#[derive(Clone, Debug, Default)]
pub struct ReportInput {
    /// Page title.
    pub title: String,
    /// `(name, value)` facts about the run.
    pub facts: Vec<(String, String)>,
    /// What is missing and how to produce it.
    pub notes: Vec<String>,
    /// Loss terms over the steps.
    pub curves: Vec<Curve>,
    /// Learned edge weights, `[K, K]` symmetric, 0 for inactive edges.
    pub edge_weights: Option<Vec<Vec<f64>>>,
    /// The skeleton's edges with weights normalized to (0, 1] (for drawing).
    pub edges: Vec<([usize; 2], f64)>,
    /// Frame sets overlaid.
    pub frames: Vec<FrameSet>,
    /// 3D poses, with captions.
    pub poses: Vec<(String, Pose3dView)>,
    /// The evaluation.
    pub evaluation: Option<Evaluation>,
    /// The label-free quality figures.
    pub quality: Option<quality::Quality>,
    /// An encoded mp4 of the overlays (see `data::video::VideoWriter`), moved into the page's
    /// folder as `overlay.mp4`.
    pub video: Option<PathBuf>,
}

/// What `write_report` wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct WrittenReport {
    /// The page.
    pub index: PathBuf,
    /// The pictures (and the video), next to it.
    pub images: Vec<PathBuf>,
}

/// Width each view is enlarged to at least (integer factors).
const MIN_VIEW_WIDTH: u32 = 256;

/// The integer enlargement that brings `width` to at least [`MIN_VIEW_WIDTH`].
pub fn enlargement(width: u32) -> u32 {
    MIN_VIEW_WIDTH.div_ceil(width.max(1)).max(1)
}

/// The size of [`frame_strip`] for views of `sizes` (`[width, height]` each).
pub fn strip_size(sizes: &[[u32; 2]]) -> [u32; 2] {
    let enlarged = sizes
        .iter()
        .map(|&[w, h]| [w, h].map(|s| s * enlargement(w)));
    let gaps = overlay::STRIP.gap * sizes.len().saturating_sub(1) as u32;
    let [width, height] = enlarged.fold([0, 0], |[w, h], [vw, vh]| [w + vw, h.max(vh)]);
    [width + gaps, height].map(|s| s.max(1))
}

/// The frame set drawn view by view, side by side.
pub fn frame_strip(frame_set: &FrameSet, edges: &[([usize; 2], f64)]) -> RgbImage {
    let drawn: Vec<RgbImage> = frame_set
        .views
        .iter()
        .map(|v| overlay::draw_view(v, edges, &plots::PALETTE, enlargement(v.frame.width())))
        .collect();
    draw::side_by_side(&drawn, &overlay::STRIP)
}

/// The command whose marker a report folder carries.
pub const REPORT: &str = "report";

/// Draws every part of `input` and writes `out/index.html` with its PNGs. The page is built
/// in a temporary sibling folder then swapped in for `out` whole; an existing `out` is replaced
/// only when it is empty or a report holding only the files the report wrote
/// ([`files::output::check_replaceable`]).
pub fn write_report(out: &Path, input: &ReportInput) -> Result<WrittenReport, ReportPageError> {
    adopt_unmarked(out)?;
    let staged = files::StagedDir::new(out, REPORT)?;
    let files = draw_into(staged.path(), input)?;
    staged.commit()?;
    Ok(WrittenReport {
        index: out.join("index.html"),
        images: files.iter().map(|f| out.join(f)).collect(),
    })
}

/// What every report page says in its head.
const GENERATOR: &str = "<meta name=\"generator\" content=\"bkind3d\">";

/// Marks a report folder written before folders carried markers as the report's, when it
/// holds a bkind3d report page and nothing but the page and the files it shows.
pub fn adopt_unmarked(out: &Path) -> Result<(), files::OutputError> {
    let Ok(page) = std::fs::read_to_string(out.join("index.html")) else {
        return Ok(());
    };
    if !(page.contains(GENERATOR) || page.contains("<title>bkind3d report")) {
        return Ok(());
    }
    let shown: Vec<&str> = page
        .split("src=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next())
        .collect();
    files::output::adopt_unmarked(out, REPORT, |f| {
        f == Path::new("index.html") || shown.iter().any(|s| Path::new(s) == f)
    })?;
    Ok(())
}

fn save(dir: &Path, file: &str, image: &RgbImage) -> Result<String, ReportPageError> {
    draw::save_png(image, &dir.join(file))?;
    Ok(file.to_string())
}

fn figure(file: String, caption: impl Into<String>) -> Figure {
    Figure {
        file,
        caption: caption.into(),
    }
}

/// Draws the PNGs into `dir` and writes the page; returns the PNG names.
fn draw_into(dir: &Path, input: &ReportInput) -> Result<Vec<String>, ReportPageError> {
    let mut sections = Vec::new();
    if !input.curves.is_empty() {
        let file = save(
            dir,
            "loss-curves.png",
            &plots::loss_curves(&input.curves, 3)?,
        )?;
        sections.push(Section {
            title: "Training losses".into(),
            text: "One panel per term of metrics.jsonl, per optimizer step.".into(),
            figures: vec![figure(file, "loss terms per step")],
            tables: Vec::new(),
            videos: Vec::new(),
        });
    }
    if !input.frames.is_empty() {
        let mut figures = Vec::new();
        for (i, frame_set) in input.frames.iter().enumerate() {
            let file = save(
                dir,
                &format!("overlay-{i:02}.png"),
                &frame_strip(frame_set, &input.edges),
            )?;
            let cameras: Vec<&str> = frame_set.views.iter().map(|v| v.camera.as_str()).collect();
            figures.push(figure(
                file,
                format!("{} — cameras {}", frame_set.caption, cameras.join(", ")),
            ));
        }
        sections.push(Section {
            title: "Keypoints over every camera".into(),
            text:
                "Coloured discs: discovered keypoints (projected with each camera's calibration, \
                   lens distortion included); yellow lines: the learned skeleton (width by edge \
                   weight); white rings: ground-truth joints."
                    .into(),
            figures,
            tables: Vec::new(),
            videos: Vec::new(),
        });
    }
    if !input.poses.is_empty() {
        let mut figures = Vec::new();
        for (i, (caption, pose)) in input.poses.iter().enumerate() {
            let file = save(
                dir,
                &format!("skeleton-3d-{i:02}.png"),
                &plots::skeleton_views(pose)?,
            )?;
            figures.push(figure(file, caption.clone()));
        }
        sections.push(Section {
            title: "3D skeleton".into(),
            text: "Orthographic views along the world axes, one scale for all three. Coloured \
                   discs and yellow lines: discovered keypoints and skeleton; grey rings: \
                   ground-truth joints (before any regression)."
                .into(),
            figures,
            tables: Vec::new(),
            videos: Vec::new(),
        });
    }
    if let Some(weights) = &input.edge_weights {
        let map = plots::heat_map(weights)?;
        let file = save(dir, "edge-weights.png", &map.image)?;
        sections.push(Section {
            title: "Learned edge weights".into(),
            text: "Keypoint x keypoint; darker is a stronger edge, inactive edges are white."
                .into(),
            figures: vec![figure(file, "edge-weight matrix")],
            tables: Vec::new(),
            videos: Vec::new(),
        });
    }
    if let Some(report) = &input.evaluation {
        if let Some(bars) = per_joint_bars(report) {
            let file = save(dir, "per-joint-error.png", &plots::bars(&bars)?)?;
            sections.push(Section {
                title: "Per-joint error".into(),
                text: "MPJPE-ms per ground-truth joint on the test split.".into(),
                figures: vec![figure(file, "per-joint MPJPE-ms")],
                tables: Vec::new(),
                videos: Vec::new(),
            });
        }
        if let Some(on_body) = &report.on_body {
            let bars = Bars {
                categories: pose::PoseSequence::keypoint_names(on_body.per_keypoint.len()),
                series: vec![(
                    "on the body".into(),
                    on_body.per_keypoint.iter().map(|s| 100.0 * s).collect(),
                )],
                axis: "% of test frames".into(),
            };
            let file = save(dir, "keypoints-on-body.png", &plots::bars(&bars)?)?;
            sections.push(Section {
                title: "Keypoints on the body".into(),
                text: format!(
                    "{:.1} % of the discovered keypoints lie within {:.1} world units ({:.0} % of \
                     the body length) of a bone of the true skeleton, over {} test frames; per \
                     keypoint, the share of frames it does. Keypoints far from the body are \
                     ones the reconstruction does not use.",
                    100.0 * on_body.share,
                    on_body.tolerance,
                    100.0 * eval::on_body::ON_BODY_FRACTION,
                    on_body.frames
                ),
                figures: vec![figure(file, "keypoints on the body, per keypoint")],
                tables: Vec::new(),
                videos: Vec::new(),
            });
        }
    }
    if let Some(quality) = &input.quality {
        sections.push(quality_section::quality_section(dir, quality)?);
    }
    if let Some(video) = &input.video {
        let file = "overlay.mp4".to_string();
        let target = dir.join(&file);
        std::fs::rename(video, &target).map_err(io_error(video))?;
        sections.push(Section {
            title: "Video".into(),
            text: "The overlays of every frame of the first test session.".into(),
            figures: Vec::new(),
            tables: Vec::new(),
            videos: vec![figure(file, "keypoints over every camera")],
        });
    }
    let files: Vec<String> = sections
        .iter()
        .flat_map(|s| s.figures.iter().chain(&s.videos).map(|f| f.file.clone()))
        .collect();
    let page = Page {
        title: input.title.clone(),
        facts: input.facts.clone(),
        notes: input.notes.clone(),
        evaluation: input.evaluation.clone(),
        sections,
    };
    let index = dir.join("index.html");
    std::fs::write(&index, html::render(&page)).map_err(io_error(&index))?;
    Ok(files)
}

/// MPJPE-ms per joint of the model and the centroid baseline.
fn per_joint_bars(report: &Evaluation) -> Option<Bars> {
    let series: Vec<(String, Vec<f64>)> = [MODEL_ROW, CENTROID_ROW]
        .iter()
        .filter_map(|name| report.row(name))
        .map(|row| {
            let values = row
                .errors
                .per_joint
                .iter()
                .map(|m| m.mean_shift_mpjpe)
                .collect();
            (row.name.clone(), values)
        })
        .collect();
    (!series.is_empty()).then(|| Bars {
        categories: report.joint_names.clone(),
        series,
        axis: "MPJPE-ms, world units".into(),
    })
}
