//! `bkind3d synth`: generate a synthetic multi-view behavioural dataset with exact 3D truth.

use anyhow::{bail, Context};
use data::SynthConfig;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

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
    #[arg(long, default_value = "rodent")]
    pub preset: String,
    /// Sessions to generate, one subject each.
    #[arg(long, default_value_t = 6)]
    pub sessions: usize,
    /// Sessions in the test split (default: a third, at least one).
    #[arg(long)]
    pub test_sessions: Option<usize>,
    /// Frames per session (default: the preset's, 900 for rodent).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Number of cameras (>= 2).
    #[arg(long, default_value_t = 4)]
    pub cameras: usize,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "128x128", allow_hyphen_values = true)]
    pub size: String,
    /// Random seed; the same seed and version give byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Add lens distortion to the cameras.
    #[arg(long)]
    pub distortion: bool,
    /// Arena side in world units (default: the preset's, 1000 mm for rodent, 7500 mm for human).
    #[arg(long)]
    pub arena: Option<f64>,
    /// Frame outputs.
    #[arg(long, value_enum, default_value = "png")]
    pub output: Output,
    /// Replace the output folder if it exists.
    #[arg(long)]
    pub force: bool,
    /// Output folder (default: `synth-<preset>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> anyhow::Result<[u32; 2]> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .with_context(|| format!("size `{text}` must look like 128x128"))?;
    let parse = |v: &str| -> anyhow::Result<u32> {
        let n: i64 = v
            .trim()
            .parse()
            .with_context(|| format!("size `{text}`: `{v}` is not a whole number"))?;
        if n <= 0 {
            bail!("size `{text}`: width and height must be positive");
        }
        u32::try_from(n).with_context(|| format!("size `{text}` is too large"))
    };
    Ok([parse(w)?, parse(h)?])
}

/// The generator settings of these arguments.
pub fn config(args: &Args) -> anyhow::Result<SynthConfig> {
    Ok(SynthConfig {
        preset: args.preset.clone(),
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
        let stem = PathBuf::from(&args.preset)
            .file_stem()
            .map_or("custom".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from(format!("synth-{stem}"))
    });
    let started = Instant::now();
    let generator = data::synth::Generator::new(&config)?;
    let bar = ProgressBar::new((config.sessions * generator.frames) as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} frame sets, {per_sec}, eta {eta}",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    bar.set_message(format!("rendering {} views", generator.rig.len()));
    let summary = generator
        .write(&out, args.force, &|done, _| bar.set_position(done))
        .with_context(|| format!("generating {}", out.display()))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_size("128x96").unwrap(), [128, 96]);
        assert_eq!(parse_size("1328X1048").unwrap(), [1328, 1048]);
        assert!(parse_size("-128x128")
            .unwrap_err()
            .to_string()
            .contains("positive"));
        assert!(parse_size("128").is_err());
        assert!(parse_size("0x5").is_err());
    }
}
