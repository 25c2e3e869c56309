//! Writes the fixed sample predictions folders (tests/common) with every format, for the
//! one-off checks with the tools users hand them to:
//!
//! ```sh
//! cargo run -p bkind3d-predictions --example write_predictions_samples -- DIR
//! python tools/check_predictions_exports.py DIR --anipose-python ANIPOSE_VENV/bin/python
//! ```
//!
//! `DIR/plain/predictions` (no metadata: what `predict` writes when the user gives none) and
//! `DIR/described/predictions` (with `tests/fixtures/metadata.toml`), each with its
//! `predictions-dlc3d` beside it.

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;

fn main() {
    let folder = PathBuf::from(
        std::env::args()
            .nth(1)
            .expect("usage: write_predictions_samples DIR"),
    );
    common::write_sample(
        &folder.join("plain/predictions"),
        predictions::Metadata::default(),
    );
    common::write_sample(&folder.join("described/predictions"), common::described());
    println!("wrote the sample predictions to {}", folder.display());
}
