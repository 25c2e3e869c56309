//! Progress bars of the long commands (indicatif), drawn on standard error.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A `progress(done, total)` callback that shows a bar labelled `message` once work starts.
pub fn callback(message: &'static str, unit: &'static str) -> impl FnMut(usize, usize) {
    let shown = ProgressBar::hidden();
    move |done, total| {
        if shown.is_hidden() {
            shown.set_draw_target(ProgressDrawTarget::stderr());
            shown.set_length(total as u64);
            shown.set_message(message);
            if let Ok(style) = ProgressStyle::with_template(&format!(
                "{{msg}} {{bar:30}} {{pos}}/{{len}} {unit} [{{elapsed_precise}}<{{eta_precise}}]"
            )) {
                shown.set_style(style);
            }
        }
        shown.set_position(done as u64);
        if done == total {
            shown.finish_and_clear();
        }
    }
}

/// Says which weights and cameras predict, and what opening the data noted (before the first
/// frame).
pub fn announce_prediction(predictor: &model::Predictor, cameras: &[String], warnings: &[String]) {
    for warning in warnings {
        eprintln!("warning: {warning}");
    }
    eprintln!(
        "predicting with {} (step {}) from cameras {}",
        predictor.weights.display(),
        predictor.step,
        cameras.join(",")
    );
}

/// Runs the label-free localiser on the sessions of `data` that have no subject track yet
/// (what a subject-centred run needs), saying so and showing its progress.
pub fn locate_missing(data: &std::path::Path, options: &data::OpenOptions) -> anyhow::Result<()> {
    let mut current = String::new();
    let mut bar: Box<dyn FnMut(usize, usize)> = Box::new(|_, _| {});
    let located = locate::locate_missing(
        data,
        options,
        &locate::LocateOptions::default(),
        &mut |session, done, total| {
            if session != current {
                current = session.to_string();
                bar = Box::new(callback("locating the subject", "frames"));
            }
            bar(done, total)
        },
    )?;
    if !located.is_empty() {
        eprintln!(
            "located the subject in {} session(s) without a track ({}); tracks in {}",
            located.len(),
            located.join(", "),
            options
                .tracks
                .clone()
                .unwrap_or_else(|| data.join(data::project::TRACKS))
                .display()
        );
    }
    Ok(())
}
