//! `results.jsonl`: one JSON object per run (its settings, whether it finished, wall times,
//! metrics and the whole evaluation), read whole and rewritten whole, atomically (temporary
//! + rename), after each run, so that a kill never leaves a half-written line.

use crate::error::ExperimentError;
use crate::grid::RunSpec;
use crate::summary::Summary;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Trained and evaluated.
    Ok,
    /// Training or evaluation failed (see the row's `error` and `log`).
    Failed,
}

/// One line of `results.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The experiment's name.
    pub experiment: String,
    /// The run's settings: variant, dataset, preset, set, seed, steps, threads.
    #[serde(flatten)]
    pub run: RunSpec,
    /// How it ended.
    pub status: Status,
    /// What failed (failed runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The log of the step that failed, relative to the experiment's output folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log: Option<PathBuf>,
    /// Wall seconds of training, summed over the sessions of a resumed run.
    #[serde(default)]
    pub train_seconds: Option<f64>,
    /// Wall seconds of evaluation (prediction included).
    #[serde(default)]
    pub evaluate_seconds: Option<f64>,
    /// The `--device` the runs were given (absent: each command's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub device: Option<String>,
    /// The git HEAD of the checkout the binary was built in, when known, with `-dirty`
    /// appended when tracked files differed from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commit: Option<String>,
    /// The headline metrics, taken from `evaluation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Summary>,
    /// The whole evaluation, as `bkind3d evaluate --json` printed it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<serde_json::Value>,
}

impl Row {
    /// Whether this row is the result of `run` (same variant and seed).
    pub fn is_of(&self, run: &RunSpec) -> bool {
        self.run.variant == run.variant && self.run.seed == run.seed
    }

    /// Training and evaluation seconds together, when both are known.
    pub fn wall_seconds(&self) -> Option<f64> {
        Some(self.train_seconds? + self.evaluate_seconds?)
    }
}

/// Reads the results file at `path` (blank lines skipped).
pub fn read_rows(path: &Path) -> Result<Vec<Row>, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|source| ExperimentError::ResultsLine {
                path: path.to_path_buf(),
                line: i + 1,
                source,
            })
        })
        .collect()
}

/// Writes `rows` to `path`, one JSON object a line, atomically.
pub fn write_rows(path: &Path, rows: &[Row]) -> Result<(), ExperimentError> {
    let mut text = String::new();
    for row in rows {
        let line = serde_json::to_string(row)
            .map_err(ExperimentError::json(path, "a row does not serialize: "))?;
        text.push_str(&line);
        text.push('\n');
    }
    files::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Puts `row` in `rows` in place of the row of the same run, keeping the runs' order of
/// `order` (rows of runs not in `order`, from an earlier version of the experiment file, are
/// kept after them).
pub fn record(rows: &mut Vec<Row>, row: Row, order: &[RunSpec]) {
    rows.retain(|r| !r.is_of(&row.run));
    rows.push(row);
    let position = |row: &Row| {
        order
            .iter()
            .position(|run| row.is_of(run))
            .unwrap_or(order.len())
    };
    rows.sort_by_key(position);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(variant: &str, seed: u64) -> RunSpec {
        RunSpec {
            variant: variant.into(),
            dataset: "d".into(),
            preset: "smoke".into(),
            set: vec!["loss.w_forward=10".into()],
            seed,
            steps: 2,
            threads: 1,
        }
    }

    fn row(variant: &str, seed: u64, status: Status) -> Row {
        Row {
            experiment: "e".into(),
            run: spec(variant, seed),
            status,
            error: None,
            log: None,
            train_seconds: Some(1.5),
            evaluate_seconds: Some(0.25),
            device: None,
            commit: None,
            metrics: None,
            evaluation: None,
        }
    }

    #[test]
    fn rows_are_kept_in_the_grid_order_and_replaced_by_run() {
        let order = [spec("a", 0), spec("a", 1), spec("b", 0)];
        let mut rows = vec![row("old", 0, Status::Ok)];
        record(&mut rows, row("b", 0, Status::Ok), &order);
        record(&mut rows, row("a", 1, Status::Failed), &order);
        record(&mut rows, row("a", 0, Status::Ok), &order);
        record(&mut rows, row("a", 1, Status::Ok), &order);
        let keys: Vec<_> = rows
            .iter()
            .map(|r| (r.run.variant.as_str(), r.run.seed, r.status))
            .collect();
        assert_eq!(
            keys,
            [
                ("a", 0, Status::Ok),
                ("a", 1, Status::Ok),
                ("b", 0, Status::Ok),
                ("old", 0, Status::Ok)
            ]
        );
    }

    #[test]
    fn rows_round_trip_through_the_file_and_a_bad_line_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.jsonl");
        let rows = vec![row("a", 0, Status::Ok), row("a", 1, Status::Failed)];
        write_rows(&path, &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 2);
        assert!(text.starts_with(r#"{"experiment":"e","variant":"a","dataset":"d","#));
        assert_eq!(read_rows(&path).unwrap(), rows);
        assert_eq!(rows[0].wall_seconds(), Some(1.75));
        std::fs::write(&path, format!("{text}\n{{\"experiment\": 1}}\n")).unwrap();
        let error = read_rows(&path).unwrap_err().to_string();
        assert!(
            error.contains("results.jsonl: line 4"),
            "the file and the line: {error}"
        );
    }
}
