//! The run folder of bkind3d, without torch: what `config.toml` holds ([`RunConfig`]: the
//! dataset, how it was opened, the scene the run trained in, the resolved preset), where each
//! file of the folder is ([`RunPaths`], with the `checkpoints/latest` marker), the metrics log
//! ([`StepMetrics`]), and the dataset reopened as the run was trained ([`RunData`]). Training
//! writes the folder; prediction, the report and the labelled videos read it.
//!
//! ```text
//! config.toml                               RunConfig
//! metrics.jsonl                             one StepMetrics per optimizer step
//! checkpoints/step-XXXXXX.{safetensors,json}
//! checkpoints/latest                        names the latest checkpoint's sidecar
//! final.{safetensors,json}                  when training finished
//! predictions/                              `bkind3d predict`'s default output
//! report/                                   `bkind3d report`'s default output
//! ```
//!
//! ```
//! let dir = tempfile::tempdir().unwrap();
//! let paths = run::RunPaths::new(dir.path());
//! assert_eq!(paths.config, dir.path().join("config.toml"));
//! assert_eq!(run::RunPaths::step_stem(42), "step-000042");
//! // Neither final weights nor a checkpoint yet: prediction would look for final.json.
//! assert_eq!(paths.best_sidecar(), dir.path().join("final.json"));
//! ```

#![warn(missing_docs)]

pub mod config;
pub mod dataset;
pub mod folder;
pub mod metrics;
pub mod paths;
pub mod shard;
pub mod tracks;

pub use config::{RunConfig, RunConfigError};
pub use dataset::{keep_run_scene, RunData};
pub use folder::{check_new_run, NewRun, RunFolderError};
pub use metrics::{MetricsLog, StepMetrics};
pub use paths::RunPaths;
pub use shard::Shard;
