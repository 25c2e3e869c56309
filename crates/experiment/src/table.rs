//! `results.md`: the results file as Markdown, one table per dataset with a row per variant
//! (per-seed values, their mean and their spread, min-max), the baselines of the dataset
//! (taken once: they do not depend on the variant), each variant's settings and the failed
//! runs. It is made from the rows alone, so that `bkind3d experiment table` remakes it from a
//! committed `results.jsonl`.

use crate::results::{Row, Status};
use crate::summary::Summary;

/// The table of `rows`.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::new();
    let names = first_appearances(rows.iter().map(|r| r.experiment.as_str()));
    let ok = rows.iter().filter(|r| r.status == Status::Ok).count();
    let wall: f64 = rows.iter().filter_map(Row::wall_seconds).sum();
    out.push_str(&format!("# Experiment {}\n\n", names.join(", ")));
    out.push_str(&format!(
        "{} runs ({ok} ok, {} failed), {} of training and evaluation in all (summed over \
         runs, which may have overlapped). Regenerate this file with `bkind3d experiment table \
         results.jsonl`.\n\n",
        rows.len(),
        rows.len() - ok,
        duration(wall)
    ));
    out.push_str(
        "Each cell: the mean (min-max over the seeds): the value of each seed, in seed order. \
         MPJPE-ms and PMPJPE in world units, and in % of the body length (% body); on body: \
         the share of discovered keypoints within 15 % of the body length of a true bone \
         (tight: 5 %); wall: seconds of training and evaluation per run. Test and validation \
         are the dataset's splits; a setting is chosen on validation.\n",
    );
    for dataset in first_appearances(rows.iter().map(|r| r.run.dataset.as_str())) {
        let rows: Vec<&Row> = rows.iter().filter(|r| r.run.dataset == dataset).collect();
        dataset_section(&mut out, dataset, &rows);
    }
    out
}

/// The values of one table column, from a run's metrics.
type Column = (&'static str, fn(&Summary) -> Option<f64>, Unit);

/// How a column's values are printed.
#[derive(Clone, Copy)]
enum Unit {
    /// World units: at least 3 significant digits.
    World,
    /// Percent, one decimal.
    Percent,
    /// Seconds, whole.
    Seconds,
}

const COLUMNS: [Column; 7] = [
    (
        "test MPJPE-ms",
        |s| Some(s.test.model()?.errors.mean_shift_mpjpe),
        Unit::World,
    ),
    (
        "test PMPJPE",
        |s| Some(s.test.model()?.errors.pmpjpe),
        Unit::World,
    ),
    (
        "test PMPJPE, % body",
        |s| Some(s.test.model()?.percent_of_body_length.pmpjpe),
        Unit::Percent,
    ),
    (
        "on body, %",
        |s| s.test.on_body.map(|share| 100.0 * share),
        Unit::Percent,
    ),
    (
        "on body (tight), %",
        |s| s.test.on_body_tight.map(|share| 100.0 * share),
        Unit::Percent,
    ),
    (
        "validation MPJPE-ms",
        |s| Some(s.validation.as_ref()?.model()?.errors.mean_shift_mpjpe),
        Unit::World,
    ),
    (
        "validation PMPJPE, % body",
        |s| {
            Some(
                s.validation
                    .as_ref()?
                    .model()?
                    .percent_of_body_length
                    .pmpjpe,
            )
        },
        Unit::Percent,
    ),
];

fn dataset_section(out: &mut String, dataset: &str, rows: &[&Row]) {
    out.push_str(&format!("\n## Dataset {dataset}\n\n"));
    let first = rows
        .iter()
        .find_map(|r| Some((*r, r.metrics.as_ref().filter(|_| r.status == Status::Ok)?)));
    if let Some((_, summary)) = first {
        out.push_str(&format!(
            "Body length: {} world units.\n\n",
            number(summary.body_length, Unit::World)
        ));
    }
    out.push_str("| variant | seeds |");
    for (name, _, _) in COLUMNS {
        out.push_str(&format!(" {name} |"));
    }
    out.push_str(" wall, s |\n|---|---|");
    out.push_str(&"---|".repeat(COLUMNS.len() + 1));
    out.push('\n');
    let variants = first_appearances(rows.iter().map(|r| r.run.variant.as_str()));
    for variant in &variants {
        let mut runs: Vec<&Row> = rows
            .iter()
            .copied()
            .filter(|r| r.run.variant == *variant)
            .collect();
        runs.sort_by_key(|r| r.run.seed);
        let seeds: Vec<String> = runs.iter().map(|r| r.run.seed.to_string()).collect();
        out.push_str(&format!("| {variant} | {} |", seeds.join(", ")));
        for (_, value, unit) in COLUMNS {
            let values: Vec<Option<f64>> =
                runs.iter().map(|r| ok_metrics(r).and_then(value)).collect();
            out.push_str(&format!(" {} |", cell(&runs, &values, unit)));
        }
        let wall: Vec<Option<f64>> = runs
            .iter()
            .map(|r| ok_metrics(r).and(r.wall_seconds()))
            .collect();
        out.push_str(&format!(" {} |\n", cell(&runs, &wall, Unit::Seconds)));
    }
    if let Some((row, summary)) = first {
        baselines(out, row, summary);
    }
    out.push_str("\nVariants:\n\n");
    for variant in &variants {
        if let Some(row) = rows.iter().find(|r| r.run.variant == *variant) {
            let run = &row.run;
            let set: Vec<String> = run.set.iter().map(|s| format!("`--set {s}`")).collect();
            out.push_str(&format!(
                "- {variant}: preset {}{}{}, steps {}, threads {}\n",
                run.preset,
                if set.is_empty() { "" } else { ", " },
                set.join(" "),
                run.steps,
                run.threads
            ));
        }
    }
    let failed: Vec<&&Row> = rows.iter().filter(|r| r.status == Status::Failed).collect();
    if !failed.is_empty() {
        out.push_str("\nFailed runs:\n\n");
        for row in failed {
            out.push_str(&format!(
                "- {}: {}{}\n",
                row.run.label(),
                row.error.as_deref().unwrap_or("failed"),
                row.log
                    .as_ref()
                    .map(|log| format!(" (log: {})", log.display()))
                    .unwrap_or_default()
            ));
        }
    }
}

/// The baselines of the dataset, from the evaluation of `row`.
fn baselines(out: &mut String, row: &Row, summary: &Summary) {
    out.push_str(&format!(
        "\nBaselines (from the evaluation of {}; they do not depend on the variant):\n\n\
         | method | test MPJPE-ms | test PMPJPE | test PMPJPE, % body | validation MPJPE-ms | \
         validation PMPJPE, % body |\n|---|---|---|---|---|---|\n",
        row.run.label()
    ));
    for method in summary.test.baselines() {
        let validation = summary
            .validation
            .as_ref()
            .and_then(|v| v.method(&method.name));
        let optional =
            |value: Option<f64>, unit| value.map(|v| number(v, unit)).unwrap_or_default();
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            method.name,
            number(method.errors.mean_shift_mpjpe, Unit::World),
            number(method.errors.pmpjpe, Unit::World),
            number(method.percent_of_body_length.pmpjpe, Unit::Percent),
            optional(validation.map(|v| v.errors.mean_shift_mpjpe), Unit::World),
            optional(
                validation.map(|v| v.percent_of_body_length.pmpjpe),
                Unit::Percent
            ),
        ));
    }
}

/// The metrics of a run that ended well.
fn ok_metrics(row: &Row) -> Option<&Summary> {
    row.metrics.as_ref().filter(|_| row.status == Status::Ok)
}

/// One cell: empty when no seed has the value; the value alone for a single seed; else the
/// mean (min-max): the per-seed values, a failed seed shown as `failed`.
fn cell(runs: &[&Row], values: &[Option<f64>], unit: Unit) -> String {
    let present: Vec<f64> = values.iter().flatten().copied().collect();
    if present.is_empty() {
        return if runs.iter().all(|r| r.status == Status::Failed) {
            "failed".into()
        } else {
            String::new()
        };
    }
    let mean = present.iter().sum::<f64>() / present.len() as f64;
    let decimals = unit.decimals(mean);
    let show = |v: f64| format!("{v:.decimals$}");
    if runs.len() == 1 {
        return show(mean);
    }
    let min = present.iter().copied().fold(f64::INFINITY, f64::min);
    let max = present.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let each: Vec<String> = runs
        .iter()
        .zip(values)
        .map(|(run, value)| match (value, run.status) {
            (Some(v), _) => show(*v),
            (None, Status::Failed) => "failed".into(),
            (None, Status::Ok) => "-".into(),
        })
        .collect();
    format!(
        "{} ({}-{}): {}",
        show(mean),
        show(min),
        show(max),
        each.join(", ")
    )
}

fn number(value: f64, unit: Unit) -> String {
    let decimals = unit.decimals(value);
    format!("{value:.decimals$}")
}

impl Unit {
    /// Decimals to print `value` with.
    fn decimals(self, value: f64) -> usize {
        match self {
            Unit::World if value.abs() > 0.0 && value.is_finite() => {
                (2 - value.abs().log10().floor() as i64).clamp(1, 6) as usize
            }
            Unit::World | Unit::Percent => 1,
            Unit::Seconds => 0,
        }
    }
}

/// `seconds` as `1 h 02 min`, `3 min 20 s` or `12 s`.
fn duration(seconds: f64) -> String {
    let total = seconds.round() as u64;
    let (hours, minutes, seconds) = (total / 3600, total / 60 % 60, total % 60);
    match (hours, minutes) {
        (0, 0) => format!("{seconds} s"),
        (0, _) => format!("{minutes} min {seconds:02} s"),
        _ => format!("{hours} h {minutes:02} min"),
    }
}

/// The distinct values of `items` in the order they first appear.
fn first_appearances<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen = Vec::new();
    for item in items {
        if !seen.contains(&item) {
            seen.push(item);
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::RunSpec;
    use crate::results::{read_rows, write_rows};
    use crate::summary::{MethodMetrics, SplitMetrics};
    use eval::Metrics;

    /// Metrics whose MPJPE-ms is `ms` and PMPJPE `p`.
    fn metrics(ms: f64, p: f64) -> Metrics {
        Metrics {
            mpjpe: ms + 50.0,
            mean_shift_mpjpe: ms,
            pmpjpe: p,
            n_mpjpe: ms - 1.0,
        }
    }

    /// A split with the model at (`ms`, `p`), body length 200, and two baselines.
    fn split(ms: f64, p: f64, on_body: f64, tight: Option<f64>) -> SplitMetrics {
        let method = |name: &str, ms: f64, p: f64| MethodMetrics {
            name: name.into(),
            errors: metrics(ms, p),
            percent_of_body_length: metrics(ms / 2.0, p / 2.0),
        };
        SplitMetrics {
            methods: vec![
                method("model", ms, p),
                method("centroid baseline", 80.0, 40.0),
                method("truth -> truth", 0.5, 0.25),
            ],
            on_body: Some(on_body),
            on_body_tight: tight,
        }
    }

    fn row(dataset: &str, variant: &str, seed: u64, summary: Option<Summary>) -> Row {
        Row {
            experiment: "known".into(),
            run: RunSpec {
                variant: variant.into(),
                dataset: dataset.into(),
                preset: "smoke".into(),
                set: vec!["loss.w_forward=10".into()],
                seed,
                steps: 2,
                threads: 1,
            },
            status: if summary.is_some() {
                crate::results::Status::Ok
            } else {
                crate::results::Status::Failed
            },
            error: summary
                .is_none()
                .then(|| "training ended with exit status: 1".into()),
            log: summary
                .is_none()
                .then(|| format!("runs/{variant}/seed-{seed}/train.log").into()),
            train_seconds: Some(100.0 + 10.0 * seed as f64),
            evaluate_seconds: Some(20.0),
            device: None,
            commit: None,
            metrics: summary,
            evaluation: None,
        }
    }

    fn today(ms: f64, p: f64, on_body: f64) -> Option<Summary> {
        Some(Summary {
            body_length: 200.0,
            test: split(ms, p, on_body, None),
            validation: None,
        })
    }

    /// The table of a results file written and read back.
    fn table_of(rows: &[Row]) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.jsonl");
        write_rows(&path, rows).unwrap();
        markdown(&read_rows(&path).unwrap())
    }

    fn line<'a>(table: &'a str, start: &str) -> &'a str {
        table
            .lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no line `{start}` in\n{table}"))
    }

    #[test]
    fn each_variant_has_its_seeds_their_mean_and_their_spread() {
        let rows = [
            row("d1", "a", 0, today(10.0, 2.0, 0.5)),
            row("d1", "a", 1, today(20.0, 4.0, 0.625)),
            row("d1", "a", 2, today(30.0, 9.0, 0.75)),
            row("d1", "b", 0, today(5.0, 1.0, 1.0)),
            row("d1", "b", 1, None),
        ];
        let table = table_of(&rows);
        assert_eq!(
            line(&table, "| a |"),
            "| a | 0, 1, 2 | 20.0 (10.0-30.0): 10.0, 20.0, 30.0 \
             | 5.00 (2.00-9.00): 2.00, 4.00, 9.00 | 2.5 (1.0-4.5): 1.0, 2.0, 4.5 \
             | 62.5 (50.0-75.0): 50.0, 62.5, 75.0 |  |  |  | 130 (120-140): 120, 130, 140 |"
        );
        assert_eq!(
            line(&table, "| b |"),
            "| b | 0, 1 | 5.00 (5.00-5.00): 5.00, failed | 1.00 (1.00-1.00): 1.00, failed \
             | 0.5 (0.5-0.5): 0.5, failed | 100.0 (100.0-100.0): 100.0, failed |  |  |  \
             | 120 (120-120): 120, failed |"
        );
        // The baselines once, from the first run; no validation yet: those cells are empty.
        assert!(table.contains("Baselines (from the evaluation of a seed 0;"));
        assert_eq!(
            line(&table, "| centroid baseline |"),
            "| centroid baseline | 80.0 | 40.0 | 20.0 |  |  |"
        );
        assert_eq!(
            line(&table, "| truth -> truth |"),
            "| truth -> truth | 0.500 | 0.250 | 0.1 |  |  |"
        );
        assert!(table.contains("Body length: 200.0 world units."));
        assert!(table.contains("- a: preset smoke, `--set loss.w_forward=10`, steps 2, threads 1"));
        assert!(table.contains(
            "- b seed 1: training ended with exit status: 1 (log: runs/b/seed-1/train.log)"
        ));
        assert!(table.contains("5 runs (4 ok, 1 failed), 10 min 40 s of training"));
    }

    #[test]
    fn validation_and_the_tight_tolerance_fill_their_columns_when_evaluated() {
        let newer = Summary {
            body_length: 200.0,
            test: split(12.0, 3.0, 0.875, Some(0.25)),
            validation: Some(split(14.0, 6.0, 0.5, Some(0.125))),
        };
        let table = table_of(&[
            row("d1", "a", 0, today(10.0, 2.0, 0.5)),
            row("d2", "c", 3, Some(newer)),
        ]);
        let sections: Vec<_> = table.lines().filter(|l| l.starts_with("## ")).collect();
        assert_eq!(sections, ["## Dataset d1", "## Dataset d2"]);
        assert_eq!(
            line(&table, "| c |"),
            "| c | 3 | 12.0 | 3.00 | 1.5 | 87.5 | 25.0 | 14.0 | 3.0 | 150 |"
        );
        // The baselines of each dataset come from its own runs: d2's have validation values.
        let d2 = &table[table.find("## Dataset d2").unwrap()..];
        assert_eq!(
            line(d2, "| centroid baseline |"),
            "| centroid baseline | 80.0 | 40.0 | 20.0 | 80.0 | 20.0 |"
        );
        let d1 = &table[..table.find("## Dataset d2").unwrap()];
        assert_eq!(
            line(d1, "| centroid baseline |"),
            "| centroid baseline | 80.0 | 40.0 | 20.0 |  |  |"
        );
    }
}
