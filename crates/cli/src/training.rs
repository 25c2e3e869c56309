//! Training with a progress bar and a clean stop: what `train` and `demo` run once their
//! trainer is built.

use crate::interrupt::{stop_flag, Interrupted};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use model::{RunEnd, Trainer};
use run::StepMetrics;
use std::time::Instant;

/// Trains to the planned total with a progress bar. On the first SIGINT / SIGTERM it saves
/// a checkpoint and returns [`Interrupted`].
pub fn train_to_end(trainer: &mut Trainer) -> Result<()> {
    for warning in trainer.warnings() {
        eprintln!("warning: {warning}");
    }
    let (pairs, per_epoch) = trainer.pairs();
    let (frames, status) = trainer.frames();
    let how = match status {
        model::frames::StoreStatus::Reused => "reused".to_string(),
        model::frames::StoreStatus::Built(why) => format!("new: {why}"),
    };
    eprintln!(
        "{}: {pairs} training pairs, {per_epoch} steps per epoch; frames in {} ({:.1} MiB, {how})",
        trainer.paths().root.display(),
        frames.path().display(),
        frames.bytes() as f64 / (1 << 20) as f64,
    );
    let bar = ProgressBar::new(trainer.total_steps()).with_position(trainer.step());
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise}<{eta_precise}] {msg}",
        )
        .context("progress bar template")?,
    );
    let started = Instant::now();
    let first = trainer.step();
    let end = trainer.run(stop_flag(), &mut |m: &StepMetrics| {
        let rate = (m.step - first) as f64 / started.elapsed().as_secs_f64();
        bar.set_position(m.step);
        bar.set_message(step_summary(m, rate));
    })?;
    bar.finish();
    if end != RunEnd::Interrupted {
        say_camera_changes(trainer);
    }
    match end {
        RunEnd::Finished => {
            eprintln!(
                "finished {} steps; weights in {}",
                trainer.step(),
                trainer.paths().final_sidecar().display()
            );
            Ok(())
        }
        RunEnd::Settled => {
            let changes: Vec<String> = trainer
                .settling_record()
                .iter()
                .filter_map(|(step, change)| change.map(|c| format!("{c:.1} % at step {step}")))
                .collect();
            eprintln!(
                "settled after {} of at most {} steps (the probe's keypoints changed, beyond an \
                 affine map, by {} of their spread); weights in {}",
                trainer.step(),
                trainer.total_steps(),
                changes.join(", "),
                trainer.paths().final_sidecar().display()
            );
            Ok(())
        }
        RunEnd::Interrupted => {
            eprintln!(
                "interrupted at step {}; checkpoint saved, continue with: bkind3d train --resume {}",
                trainer.step(),
                trainer.paths().root.display()
            );
            Err(Interrupted.into())
        }
    }
}

/// With the cameras refined: how far each moved, and where the refined rig is.
fn say_camera_changes(trainer: &Trainer) {
    let Some(changes) = trainer.camera_changes() else {
        return;
    };
    let units = trainer
        .scene()
        .units
        .map_or("world units", |unit| unit.symbol());
    let moved: Vec<String> = changes
        .iter()
        .skip(1)
        .map(|c| {
            format!(
                "{} {:.3} deg, {:.2} {units}",
                c.name, c.rotation_deg, c.centre_moved
            )
        })
        .collect();
    eprintln!(
        "cameras refined against {} (held): {}; rig in {}",
        changes.first().map_or("", |c| c.name.as_str()),
        moved.join("; "),
        trainer.paths().refined_calibration.display()
    );
}

/// One line of loss terms and speed.
fn step_summary(m: &StepMetrics, steps_per_second: f64) -> String {
    format!(
        "loss {:.4} (recon {:.4} sep {:.4} len {:.4}{}) edges {} {:.2} steps/s{}",
        m.total,
        m.recon,
        m.separation,
        m.length,
        if m.silhouette > 0.0 {
            format!(" sil {:.4}", m.silhouette)
        } else {
            String::new()
        },
        m.active_edges,
        steps_per_second,
        if m.constraints { "" } else { " [recon only]" }
    )
}

/// Times the first steps and prints how long the rest will take.
pub fn announce_duration(trainer: &mut Trainer, timed_steps: u64) -> Result<()> {
    let remaining = trainer.total_steps().saturating_sub(trainer.step());
    if remaining <= timed_steps || timed_steps < 2 {
        return Ok(());
    }
    let mut seconds = Vec::new();
    for _ in 0..timed_steps {
        seconds.push(trainer.train_step()?.seconds);
    }
    // The first step pays for libtorch's warm-up; the others are typical.
    let typical = seconds[1..].iter().sum::<f64>() / (seconds.len() - 1) as f64;
    let estimate = typical * (remaining - timed_steps) as f64;
    eprintln!(
        "training: {remaining} steps at {typical:.2} s/step: about {:.0} min {:.0} s",
        (estimate / 60.0).floor(),
        estimate % 60.0
    );
    Ok(())
}
