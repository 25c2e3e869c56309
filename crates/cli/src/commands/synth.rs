//! `bkind3d synth`: generate a synthetic multi-view behavioural dataset with exact 3D truth.
//! The settings are checked first, and what they need (disk, memory) estimated and refused
//! when it cannot fit; Ctrl-C or SIGTERM stops at the next batch of frames, writes nothing and
//! exits with status 130.

use crate::args::{parse_count, parse_seed, parse_size};
use crate::interrupt::{stop_flag, Interrupted};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;
use synth::{Realism, SynthConfig};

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
    #[arg(long, default_value_t = 8, value_parser = parse_count, allow_hyphen_values = true)]
    sessions: usize,
    /// Sessions in the test split (default: a third, at least one).
    #[arg(long, value_parser = parse_count, allow_hyphen_values = true)]
    test_sessions: Option<usize>,
    /// Sessions in the validation split, on which settings are chosen (default: a quarter,
    /// none below 4 sessions).
    #[arg(long, value_parser = parse_count, allow_hyphen_values = true)]
    validation_sessions: Option<usize>,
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
    /// Writes one camera's calibration off by a known amount, CAMERA,DEGREES,SHIFT (as
    /// cam_1,1,20: turned by 1 degree about its centre and moved by 20 world units, axis and
    /// direction drawn from --seed); the views are rendered by the true rig, kept in
    /// ground-truth/calibration-true.toml.
    #[arg(long, value_name = "CAMERA,DEGREES,SHIFT")]
    miscalibrate: Option<synth::generator::miscalibration::Miscalibration>,
    /// Frame outputs.
    #[arg(long, value_enum, default_value = "mp4")]
    output: Output,
    #[command(flatten)]
    realism: RealismArgs,
    /// Replace the output folder if it exists.
    #[arg(long)]
    force: bool,
    /// Output folder (default: `synth-<skeleton>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// How far the benchmark departs from a clean studio; each option overrides the default (or,
/// with `--clean`, the clean benchmark's value).
#[derive(clap::Args, Debug)]
#[command(next_help_heading = "Realism")]
pub struct RealismArgs {
    /// Every effect off: the subject walks head first under fixed light, no noise, grey
    /// shadows, no distractors, nearly lossless video (the benchmark before these options).
    #[arg(long)]
    clean: bool,
    /// Share of the travelled distance covered backwards [default: 0.25].
    #[arg(long, value_name = "SHARE")]
    backward: Option<f64>,
    /// Share of the travelled distance covered sideways [default: 0.05].
    #[arg(long, value_name = "SHARE")]
    sideways: Option<f64>,
    /// Relative frequency of turning on the spot [default: 0.12].
    #[arg(long, value_name = "WEIGHT")]
    pivot: Option<f64>,
    /// Relative frequency of long rests, 3-8 s nearly still [default: 0.1].
    #[arg(long, value_name = "WEIGHT")]
    rest: Option<f64>,
    /// Relative frequency of grooming [default: 0.07].
    #[arg(long, value_name = "WEIGHT")]
    groom: Option<f64>,
    /// Pose variation beyond heading: bends, rearing heights, slow movements [default: 1.5].
    #[arg(long, value_name = "SCALE")]
    pose_variation: Option<f64>,
    /// Auto-exposure: each camera's gain wanders by up to this fraction [default: 0.15].
    #[arg(long, value_name = "FRACTION")]
    exposure: Option<f64>,
    /// Lighting drift over a session, a fraction of the light [default: 0.2].
    #[arg(long, value_name = "FRACTION")]
    drift: Option<f64>,
    /// Flicker of the light (mains ripple against the frame rate) [default: 0.03].
    #[arg(long, value_name = "FRACTION")]
    flicker: Option<f64>,
    /// Sensor noise at mid-grey, in 8-bit levels [default: 3].
    #[arg(long, value_name = "LEVELS")]
    noise: Option<f64>,
    /// Colour cast of shadows, 0 (grey) to 1 (bluish) [default: 0.6].
    #[arg(long, value_name = "AMOUNT")]
    shadow_tint: Option<f64>,
    /// H.264 constant rate factor of the videos, 0-51 [default: 23].
    #[arg(long, value_name = "CRF")]
    crf: Option<u8>,
    /// Share of the first camera's frames it loses, in bursts of 0.2-1 s recorded black
    /// [default: 0].
    #[arg(long, value_name = "FRACTION")]
    dropped_frames: Option<f64>,
    /// Reflectance of the arena walls (the subject's mirror images) [default: 0.25].
    #[arg(long, value_name = "FRACTION")]
    reflections: Option<f64>,
    /// Bedding patches on the floor, pushed about by the subject [default: 24].
    #[arg(long, value_name = "N")]
    bedding: Option<usize>,
    /// Visits of an experimenter's gloved hand per minute [default: 2].
    #[arg(long, value_name = "RATE")]
    hands_per_minute: Option<f64>,
}

impl RealismArgs {
    /// The realism these options ask for.
    pub fn realism(&self) -> Realism {
        let mut r = if self.clean {
            Realism::clean()
        } else {
            Realism::default()
        };
        let set = |value: Option<f64>, field: &mut f64| {
            if let Some(v) = value {
                *field = v;
            }
        };
        set(self.backward, &mut r.motion.backward);
        set(self.sideways, &mut r.motion.sideways);
        set(self.pivot, &mut r.motion.pivot);
        set(self.rest, &mut r.motion.rest);
        set(self.groom, &mut r.motion.groom);
        set(self.pose_variation, &mut r.motion.pose);
        set(self.exposure, &mut r.imaging.exposure);
        set(self.drift, &mut r.imaging.drift);
        set(self.flicker, &mut r.imaging.flicker);
        set(self.noise, &mut r.imaging.noise);
        set(self.shadow_tint, &mut r.imaging.shadow_tint);
        set(self.dropped_frames, &mut r.imaging.dropped);
        set(self.reflections, &mut r.distractors.reflections);
        set(self.hands_per_minute, &mut r.distractors.hands_per_minute);
        if let Some(crf) = self.crf {
            r.imaging.crf = crf;
        }
        if let Some(bedding) = self.bedding {
            r.distractors.bedding = bedding;
        }
        r
    }
}

/// The generator settings of these arguments.
pub fn config(args: &Args) -> anyhow::Result<SynthConfig> {
    Ok(SynthConfig {
        skeleton: args.skeleton.clone(),
        sessions: args.sessions,
        test_sessions: args.test_sessions,
        validation_sessions: args.validation_sessions,
        frames: args.frames,
        cameras: args.cameras,
        size: parse_size(&args.size)?,
        seed: args.seed,
        distortion: args.distortion,
        png: args.output != Output::Mp4,
        video: args.output != Output::Png,
        arena: args.arena,
        realism: args.realism.realism(),
        miscalibration: args.miscalibrate.clone(),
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
    // An existing folder replaced with --force frees its space only at the end.
    files::DiskNeed {
        path: out.clone(),
        bytes: estimate.disk_bytes,
        what: format!(
            "{} frame sets of {} images ({})",
            estimate.frame_sets,
            config.cameras,
            match (config.png, config.video) {
                (true, true) => "PNG frames and videos",
                (true, false) => "PNG frames",
                _ => "videos",
            }
        ),
        advice: "use fewer --sessions, --frames or --cameras, or a smaller --size".into(),
    }
    .check()?;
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
        "wrote {}: {} ({} joints), {} train + {} validation + {} test sessions of {} frames, {} \
         cameras at {}x{}, in {:.1} s",
        summary.root.display(),
        summary.skeleton,
        summary.joints,
        summary.split.train.len(),
        summary.split.validation.len(),
        summary.split.test.len(),
        summary.frames_per_session,
        generator.rig.len(),
        summary.scene.size[0],
        summary.scene.size[1],
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
