//! `bkind3d merge`: the predictions folder of a sharded `predict` (`--shard I/N`, one per
//! task of a cluster array job) written from its shards' chunks, as one `predict` with the
//! same options would have written it.

use crate::commands::predict::Options;
use crate::progress;
use anyhow::Result;
use model::predict::shard::merge_shards;

/// Arguments of `bkind3d merge`: those of the `predict --shard` runs it merges.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: Options,
}

/// Runs `bkind3d merge`.
pub fn run(args: Args) -> Result<()> {
    let options = &args.options;
    let (request, outputs) = options.request()?;
    let merged = merge_shards(
        &request,
        &outputs,
        options.device.resolve()?,
        &mut progress::announce_prediction,
        &mut progress::callback("merging", "frame sets"),
    )
    .map_err(crate::interrupt::prediction_error)?;
    eprintln!(
        "merged the shards' keypoints of {} session(s) into {} ({})",
        merged.sessions.len(),
        merged.out.display(),
        options.format_names().join(", ")
    );
    Ok(())
}
