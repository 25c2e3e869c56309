//! The report's HTML: one self-contained page (inline CSS, no JavaScript, no external URLs)
//! linking the PNGs written next to it by relative names.

use eval::evaluation::{MODEL_ROW, TRAIN_FIT_ROW};
use eval::Evaluation;
use eval::Metrics;
use std::fmt::Write;

/// Escapes text for HTML element content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A figure of the page: a PNG next to it and its caption.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File name relative to the page.
    pub file: String,
    /// Caption (plain text).
    pub caption: String,
}

/// A table of plain-text cells: a header row and the rows under it.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as many cells as the header.
    pub rows: Vec<Vec<String>>,
}

/// A section: heading, explanatory text, tables, figures.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Heading (plain text).
    pub title: String,
    /// Paragraph under the heading (plain text).
    pub text: String,
    /// Tables under the text, in order.
    pub tables: Vec<Table>,
    /// Figures, in order.
    pub figures: Vec<Figure>,
    /// Videos (mp4 next to the page) shown with the browser's own controls.
    pub videos: Vec<Figure>,
}

/// Everything the page shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Page {
    /// Title (plain text).
    pub title: String,
    /// `(name, value)` facts about the run.
    pub facts: Vec<(String, String)>,
    /// Notes on what is missing and how to produce it.
    pub notes: Vec<String>,
    /// The evaluation, when there is one (rendered as tables after the sections).
    pub evaluation: Option<Evaluation>,
    /// Sections, in order.
    pub sections: Vec<Section>,
}

const STYLE: &str = "body{font-family:-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;\
max-width:1140px;margin:24px auto;padding:0 16px;color:#222;line-height:1.45}\
h1{font-size:26px;margin-bottom:4px}h2{font-size:20px;margin-top:34px;border-bottom:1px solid #ddd;\
padding-bottom:4px}table{border-collapse:collapse;margin:10px 0;font-size:14px}\
td,th{border:1px solid #ddd;padding:4px 10px;text-align:right}th{background:#f4f6f8}\
td:first-child,th:first-child{text-align:left}table.facts td{text-align:left}\
figure{margin:14px 0}img,video{max-width:100%;border:1px solid #eee}\
figcaption{font-size:13px;color:#555}.note{background:#fff6dd;border:1px solid #f0d98a;\
padding:8px 12px;margin:8px 0;font-size:14px}.legend span{display:inline-block;margin-right:18px}\
p.small{font-size:13px;color:#555}";

/// The page's HTML text.
pub fn render(page: &Page) -> String {
    let mut html = String::new();
    let title = escape(&page.title);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"generator\" content=\"bkind3d\"><title>{title}</title><style>{STYLE}</style></head><body>\n<h1>{title}</h1>\n"
    );
    html.push_str("<table class=\"facts\">\n");
    for (name, value) in &page.facts {
        let _ = writeln!(
            html,
            "<tr><th>{}</th><td>{}</td></tr>",
            escape(name),
            escape(value)
        );
    }
    html.push_str("</table>\n");
    for note in &page.notes {
        let _ = writeln!(html, "<div class=\"note\">{}</div>", escape(note));
    }
    if let Some(report) = &page.evaluation {
        metrics_tables(&mut html, report);
    }
    for section in &page.sections {
        let _ = writeln!(html, "<h2>{}</h2>", escape(&section.title));
        if !section.text.is_empty() {
            let _ = writeln!(html, "<p class=\"small\">{}</p>", escape(&section.text));
        }
        for table in &section.tables {
            table_html(&mut html, table);
        }
        for figure in &section.figures {
            let _ = writeln!(
                html,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                escape(&figure.file),
                escape(&figure.caption),
                escape(&figure.caption)
            );
        }
        for video in &section.videos {
            let _ = writeln!(
                html,
                "<figure><video controls loop muted src=\"{}\"></video><figcaption>{}</figcaption></figure>",
                escape(&video.file),
                escape(&video.caption)
            );
        }
    }
    html.push_str("</body></html>\n");
    html
}

/// Appends `table` as an HTML table, every cell escaped.
fn table_html(html: &mut String, table: &Table) {
    html.push_str("<table><tr>");
    for name in &table.header {
        let _ = write!(html, "<th>{}</th>", escape(name));
    }
    html.push_str("</tr>\n");
    for row in &table.rows {
        html.push_str("<tr>");
        for cell in row {
            let _ = write!(html, "<td>{}</td>", escape(cell));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
}

fn values(m: &Metrics) -> [f64; 4] {
    [m.mpjpe, m.mean_shift_mpjpe, m.pmpjpe, m.n_mpjpe]
}

const HEADERS: &str = "<th>MPJPE</th><th>MPJPE-ms</th><th>PMPJPE</th><th>N-MPJPE</th>";

fn cells(html: &mut String, m: &Metrics, body: f64) {
    for v in values(m) {
        let _ = write!(html, "<td>{v:.3}</td>");
    }
    for v in values(&m.scaled(100.0 / body)) {
        let _ = write!(html, "<td>{v:.2}%</td>");
    }
}

fn metrics_tables(html: &mut String, report: &Evaluation) {
    let body = report.body_length.value;
    let _ = writeln!(
        html,
        "<h2>Metrics (test split)</h2>\n<p class=\"small\">Regressor: {}. Body length {:.3} \
         world units ({}). Train: {} frames used of {} in [{}]; test: {} used of {} in [{}]. \
         MPJPE-ms removes the mean shift (the paper's MPJPE); PMPJPE aligns by a similarity \
         without reflection; N-MPJPE by the optimal scale.</p>",
        escape(&report.regressor),
        body,
        escape(&report.body_length.definition),
        report.train.used_frames,
        report.train.truth_frames,
        escape(&report.train.sessions.join(", ")),
        report.test.used_frames,
        report.test.truth_frames,
        escape(&report.test.sessions.join(", ")),
    );
    let _ = writeln!(
        html,
        "<table><tr><th rowspan=\"2\">method</th><th colspan=\"4\">world units</th>\
         <th colspan=\"4\">% of body length</th></tr><tr>{HEADERS}{HEADERS}</tr>"
    );
    for row in &report.rows {
        let _ = write!(html, "<tr><td>{}</td>", escape(&row.name));
        cells(html, &row.errors.mean, body);
        html.push_str("</tr>\n");
    }
    if let Some(fit) = &report.train_fit {
        let _ = write!(html, "<tr><td>{TRAIN_FIT_ROW} (the regressor's fit)</td>");
        cells(html, fit, body);
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
    if let Some(model) = report.row(MODEL_ROW) {
        let _ = writeln!(
            html,
            "<details><summary>Per-joint errors ({MODEL_ROW})</summary>\n<table><tr><th>joint</th>\
             {HEADERS}{HEADERS}</tr>"
        );
        for (name, m) in report.joint_names.iter().zip(&model.errors.per_joint) {
            let _ = write!(html, "<tr><td>{}</td>", escape(name));
            cells(html, m, body);
            html.push_str("</tr>\n");
        }
        html.push_str("</table></details>\n");
    }
}
