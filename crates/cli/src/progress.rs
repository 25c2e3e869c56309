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
