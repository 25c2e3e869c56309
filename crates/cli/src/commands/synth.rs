//! `bkind3d synth`: generate a synthetic multi-view behavioural dataset with exact 3D truth.
//! The settings are checked first, and what they need (disk, memory) estimated and refused
//! when it cannot fit; Ctrl-C or SIGTERM stops at the next batch of frames, writes nothing and
//! exits with status 130.

use crate::args::{parse_count, parse_seed, parse_size};
use crate::interrupt::{stop_flag, Interrupted};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;
use synth::human_bytes;
use synth::SynthConfig;

/// Which frame outputs to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Output {
    /// `frames/<session>/<cam>/%06d.png`.
    Png,
    /// `videos-raw/<session>/<cam>.mp4` (needs ffmpeg).
    Mp4,
    /// Both.
    Both,
}

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Built-in skeleton (`rodent`, `human`) or the path of a skeleton TOML file.
    #[arg(long, visible_alias = "preset", default_value = "rodent")]
    skeleton: String,
    /// Sessions to generate, one subject each.
    #[arg(long, default_value_t = 6, value_parser = parse_count, allow_hyphen_values = true)]
    sessions: usize,
    /// Sessions in the test split (default: a third, at least one).
    #[arg(long, value_parser = parse_count, allow_hyphen_values = true)]
    test_sessions: Option<usize>,
    /// Frames per session (default: the skeleton's, 900 for rodent).
    #[arg(long, value_parser = parse_count, allow_hyphen_values = true)]
    frames: Option<usize>,
    /// Number of cameras (>= 2).
    #[arg(long, default_value_t = 4, value_parser = parse_count, allow_hyphen_values = true)]
    cameras: usize,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "128x128", allow_hyphen_values = true)]
    size: String,
    /// Random seed; the same seed and version give byte-identical files.
    #[arg(long, default_value_t = 0, value_parser = parse_seed, allow_hyphen_values = true)]
    seed: u64,
    /// Add lens distortion to the cameras.
    #[arg(long)]
    distortion: bool,
    /// Arena side in world units (default: the skeleton's, 1000 mm for rodent, 7500 mm for human).
    #[arg(long, allow_hyphen_values = true)]
    arena: Option<f64>,
    /// Frame outputs.
    #[arg(long, value_enum, default_value = "png")]
    output: Output,
    /// Replace the output folder if it exists.
    #[arg(long)]
    force: bool,
    /// Output folder (default: `synth-<skeleton>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The generator settings of these arguments.
pub fn config(args: &Args) -> anyhow::Result<SynthConfig> {
    Ok(SynthConfig {
        skeleton: args.skeleton.clone(),
        sessions: args.sessions,
        test_sessions: args.test_sessions,
        frames: args.frames,
        cameras: args.cameras,
        size: parse_size(&args.size)?,
        seed: args.seed,
        distortion: args.distortion,
        png: args.output != Output::Mp4,
        video: args.output != Output::Png,
        arena: args.arena,
    })
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = config(&args)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = PathBuf::from(&args.skeleton)
            .file_stem()
            .map_or("custom".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from(format!("synth-{stem}"))
    });
    let estimate = synth::estimate(&config)?;
    if let Some(free) = files::free_disk_bytes(&out) {
        // An existing folder replaced with --force frees its space only at the end.
        if estimate.disk_bytes > free {
            bail!(
                "{}: {} frame sets of {} images need about {} of disk ({}), the file system \
                 there has {} free: use fewer --sessions, --frames or --cameras, or a smaller --size",
                out.display(),
                estimate.frame_sets,
                config.cameras,
                human_bytes(estimate.disk_bytes),
                match (config.png, config.video) {
                    (true, true) => "PNG frames and videos",
                    (true, false) => "PNG frames",
                    _ => "videos",
                },
                human_bytes(free)
            );
        }
    }
    eprintln!("generating {}: {}", out.display(), estimate.describe());
    let started = Instant::now();
    let generator = synth::Generator::new(&config)?;
    let stop = stop_flag();
    let bar = ProgressBar::new((config.sessions * generator.frames) as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} frame sets, {per_sec}, eta {eta}",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    bar.set_message(format!("rendering {} views", generator.rig.len()));
    let written = generator.write_until(&out, args.force, &|done, _| bar.set_position(done), stop);
    if stop.load(Ordering::SeqCst) {
        bar.abandon();
        eprintln!(
            "interrupted: {} was not written (nothing half-written is left)",
            out.display()
        );
        return Err(Interrupted.into());
    }
    let summary = written.with_context(|| format!("generating {}", out.display()))?;
    bar.finish_and_clear();
    println!(
        "wrote {}: {} ({} joints), {} train + {} test sessions of {} frames, {} cameras at {}x{}, in {:.1} s",
        summary.root.display(),
        summary.skeleton,
        summary.joints,
        summary.split.train.len(),
        summary.split.test.len(),
        summary.frames_per_session,
        generator.rig.len(),
        summary.scene.size[0],
        summary.scene.size[1],
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
