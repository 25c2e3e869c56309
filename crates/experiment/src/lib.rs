//! Experiments of bkind3d: a grid of training variants over seeds, run as child processes of
//! the `bkind3d` binary (one after another or N at a time), resumable after a kill, with one
//! results file and its Markdown table. No torch: the runs happen in the children.
//!
//! # The experiment file
//!
//! ```toml
//! name = "arena-500"          # names the rows; the default output folder is runs/NAME
//!
//! [defaults]                  # every variant, unless it says otherwise
//! steps = 3000                # optimizer steps per run (required here or per variant)
//! threads = 1                 # libtorch threads per run (required: it changes results)
//! seeds = [0, 1, 2]           # train.seed of each run (default [0])
//! jobs = 2                    # runs at once (default 1; --jobs wins)
//! # preset, dataset and set may be given here too; set comes before the variant's own
//!
//! [[datasets]]
//! name = "arena500"
//! synth = ["--arena", "500", "--seed", "0"]   # made once: bkind3d synth ARGS --out OUT/datasets/arena500
//! # or: path = "some/dataset"                 # an existing dataset, relative to this file
//!
//! [[variants]]
//! name = "cpu-room"
//! dataset = "arena500"        # may be left out when there is one dataset
//! preset = "cpu-room"
//! set = ["loss.w_forward=10"] # --set overrides (not train.seed or train.steps)
//! # steps, threads and seeds may be given per variant
//! ```
//!
//! Each run is a variant at one seed: `bkind3d train --data D --preset P --set ... --set
//! train.seed=S --steps N --threads T --out OUT/runs/VARIANT/seed-S`, then `bkind3d evaluate
//! --run RUN --data D --json`, each child's output in `train.log` / `evaluate.log` of the run
//! folder, the evaluation in `evaluation.json` and the runner's record of the run (its
//! settings and training wall time) in `experiment.json`. Names become folder names:
//! letters, digits, `-`, `_`, `.`. Unknown keys are errors.
//!
//! # The output folder
//!
//! - `datasets/NAME` (+ `NAME.log`, `NAME.synth.json`: the synth arguments it was made with);
//! - `runs/VARIANT/seed-S`: the run folders;
//! - `results.jsonl`: one JSON object per run ([`Row`]): `experiment`, `variant`, `dataset`,
//!   `preset`, `set`, `seed`, `steps`, `threads`, `status` (`ok` or `failed`, with `error`
//!   and `log`), `train_seconds`, `evaluate_seconds`, `device`, `commit` (the HEAD the binary
//!   was built at, when known), `metrics` ([`Summary`]: every evaluation row's mean errors in world units and in
//!   % of the body length, and the on-body shares, on the test split and, where evaluated, on
//!   the validation split) and `evaluation` (the whole `evaluate --json` output);
//! - `results.md`: the table ([`markdown`]), remade from `results.jsonl` alone by `bkind3d
//!   experiment table`;
//! - `.experiment.lock`: held while a runner works there (a second one refuses to start).
//!
//! # Resuming
//!
//! Run the same command again: a run whose row says `ok` is skipped, one whose training
//! finished (`final.json`) is only evaluated, one that began (`config.toml`) goes on with
//! `train --resume`, a failed one is tried again. A row or run folder made with other
//! settings than the file now gives is an error, never reused: change a variant's settings
//! under a new name, or use another output folder.

#![warn(missing_docs)]

mod child;
pub mod error;
pub mod grid;
pub mod results;
pub mod runner;
pub mod spec;
pub mod state;
pub mod summary;
pub mod table;

pub use error::ExperimentError;
pub use grid::{Plan, RunSpec};
pub use results::{read_rows, Row, Status};
pub use runner::{run, Event, Outcome, RunnerOptions};
pub use spec::ExperimentFile;
pub use state::{Action, DatasetAction, State};
pub use summary::Summary;
pub use table::markdown;
