//! What a bkind3d run produced, scored and shown: the paper's protocol applied to a dataset's
//! own split and ground truth ([`score_dataset`]), and the report page of a run ([`page`])
//! assembled from its folder ([`write_run_report`]): loss curves, the discovered keypoints and
//! skeleton over every camera next to the true joints, 3D views, the edge-weight heat map,
//! per-joint errors and the metrics table, the label-free quality figures, as PNGs, one HTML
//! page and optionally an mp4.
//!
//! ```
//! use report::page::{write_report, ReportInput};
//! let dir = tempfile::tempdir().unwrap();
//! let input = ReportInput { title: "an empty run".into(), ..ReportInput::default() };
//! let written = write_report(&dir.path().join("report"), &input).unwrap();
//! let html = std::fs::read_to_string(&written.index).unwrap();
//! assert!(html.contains("an empty run"));
//! ```

#![warn(missing_docs)]

pub mod error;
pub mod label;
pub mod page;
pub mod run_report;
pub mod score;

pub use error::ReportError;
pub use label::{label_run, write_labelled_videos, LabelError, LabelOptions, LabelRun, LabelStyle};
pub use run_report::{
    label_free_quality, write_run_report, RunReportOptions, RunReportSummary,
    DEFAULT_QUALITY_FRAMES,
};
pub use score::score_dataset;
