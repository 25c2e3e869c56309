//! Arguments several commands share: the device, the dataset-opening flags laid over the
//! options a run was trained with, a run's dataset and predictions folder, `WIDTHxHEIGHT` sizes, and counts and seeds with messages
//! that say what is wrong with them.

use anyhow::{bail, Context, Result};
use data::{Layout, OpenOptions};
use std::path::{Path, PathBuf};

/// Where the network runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Device {
    /// The CPU.
    Cpu,
    /// The first CUDA GPU (an error when there is none).
    Cuda,
    /// CUDA when a GPU is available, else the CPU.
    #[default]
    Auto,
}

impl Device {
    /// The libtorch device.
    pub fn resolve(self) -> Result<tch::Device> {
        match self {
            Device::Cpu => Ok(tch::Device::Cpu),
            Device::Cuda if tch::Cuda::is_available() => Ok(tch::Device::Cuda(0)),
            Device::Cuda => bail!(
                "--device cuda: no CUDA device is available (is the binary built with --features cuda?)"
            ),
            Device::Auto => Ok(tch::Device::cuda_if_available()),
        }
    }
}

/// Where training stores its decoded, resized frames (one file per dataset, input size and
/// view set, reused by later runs): `--frame-store DIR`, else `$BKIND3D_FRAME_STORE`, else
/// `$XDG_CACHE_HOME/bkind3d/frames`, else `~/.cache/bkind3d/frames`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct FrameStoreArgs {
    /// Folder of the frame store (default: $BKIND3D_FRAME_STORE, else ~/.cache/bkind3d/frames).
    #[arg(long, value_name = "DIR")]
    pub frame_store: Option<PathBuf>,
}

impl FrameStoreArgs {
    /// The folder to use.
    pub fn dir(&self) -> PathBuf {
        let from_env = |name: &str| {
            std::env::var_os(name)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        self.frame_store
            .clone()
            .or_else(|| from_env("BKIND3D_FRAME_STORE"))
            .or_else(|| from_env("XDG_CACHE_HOME").map(|d| d.join("bkind3d/frames")))
            .or_else(|| from_env("HOME").map(|d| d.join(".cache/bkind3d/frames")))
            .unwrap_or_else(|| PathBuf::from(".bkind3d-frames"))
    }
}

/// Parses `WIDTHxHEIGHT` (positive whole numbers), e.g. `1328x1048`.
pub fn parse_size(text: &str) -> Result<[u32; 2]> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .with_context(|| format!("size `{text}` must look like WIDTHxHEIGHT, e.g. 128x128"))?;
    let parse = |v: &str| -> Result<u32> {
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

/// The dataset and the predictions folder of a trained run, for the commands that read its
/// predictions (`check`, `label`, `report`).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PredictionsArgs {
    /// Dataset (default: the one the predictions were made on, else the one the run was
    /// trained on).
    #[arg(long)]
    pub data: Option<PathBuf>,
    #[command(flatten)]
    pub data_args: DataArgs,
    /// Predictions folder written by `bkind3d predict` (default: RUN/predictions).
    #[arg(long)]
    pub predictions: Option<PathBuf>,
}

impl PredictionsArgs {
    /// The predictions folder of `run`.
    pub fn folder(&self, run: &Path) -> PathBuf {
        self.predictions
            .clone()
            .unwrap_or_else(|| run::RunPaths::new(run).predictions)
    }

    /// The dataset to read `run`'s predictions with: `--data`, else the one they were made on
    /// (`None`: the run's own).
    pub fn dataset(&self, run: &Path) -> Option<PathBuf> {
        self.data
            .clone()
            .or_else(|| predictions::Manifest::dataset_of(&self.folder(run)))
    }

    /// How to open it: the flags given over the options `config` was trained with.
    pub fn open_options(&self, config: &run::RunConfig) -> OpenOptions {
        self.data_args.apply(&config.data_options)
    }
}

/// How to open `--data` (every flag left out keeps the run's, or the default, value).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct DataArgs {
    /// Dataset layout: auto, synthetic, anipose, rat7m or h36m.
    #[arg(long)]
    pub layout: Option<Layout>,
    /// Rat7M: keep every n-th mocap sample (the paper evaluates every 240th; 1 to 100000).
    #[arg(long, value_name = "N", value_parser = parse_step)]
    pub rat7m_frame_step: Option<usize>,
    /// Human3.6M: keep every n-th frame of the test subjects (the paper: 16; 1 to 100000).
    #[arg(long, value_name = "N", value_parser = parse_step)]
    pub h36m_test_frame_step: Option<usize>,
    /// Subjects of the test split for Rat7M / Human3.6M, comma-separated (default: the paper's).
    #[arg(long, value_delimiter = ',', value_name = "S,S")]
    pub test_subjects: Option<Vec<String>>,
    /// Side of the reconstruction cube, world units (over the project's, the subject tracks'
    /// and the cameras' estimate).
    #[arg(long, value_name = "SIDE", value_parser = parse_side)]
    pub cube_side: Option<f64>,
    /// Centre of the reconstruction cube, world units (over the project's, the subject
    /// tracks' and the cameras' estimate).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub cube_centre: Option<[f64; 3]>,
    /// Side of the subject-centred cube, world units (model.cube = "subject"; default: the
    /// subject tracks' suggestion).
    #[arg(long, value_name = "SIDE", value_parser = parse_side)]
    pub subject_side: Option<f64>,
    /// Folder of the subject tracks `bkind3d locate` wrote (default: DATA/bkind3d-locate).
    #[arg(long, value_name = "DIR")]
    pub tracks: Option<PathBuf>,
}

/// The largest length an option takes, world units: 10 km in millimetres (a side or a
/// coordinate beyond it is a unit or typing mistake, and overflows the volume's arithmetic).
pub const MAX_LENGTH: f64 = 1e7;

/// Parses a positive finite number.
fn parse_positive(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{text}` is not a positive number")),
    }
}

/// Parses a cube's side: a positive number of world units up to [`MAX_LENGTH`].
fn parse_side(text: &str) -> Result<f64, String> {
    let side = parse_positive(text)?;
    if side > MAX_LENGTH {
        return Err(format!(
            "`{text}` is out of range: a side is a positive length up to {MAX_LENGTH:e} world units"
        ));
    }
    Ok(side)
}

/// Parses a frame step: a whole number from 1 to 100000.
fn parse_step(text: &str) -> Result<usize, String> {
    match parse_count(text)? {
        n @ 1..=100_000 => Ok(n),
        n => Err(format!(
            "`{n}` is out of range: a frame step is from 1 to 100000"
        )),
    }
}

/// Parses `X,Y,Z` (three finite numbers, each within [`MAX_LENGTH`] of the origin).
fn parse_point(text: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{text}` is not X,Y,Z (three numbers separated by commas)"))?;
    match values[..] {
        [x, y, z] if values.iter().all(|v| v.is_finite() && v.abs() <= MAX_LENGTH) => {
            Ok([x, y, z])
        }
        _ => Err(format!(
            "`{text}` is not X,Y,Z (three finite numbers from -{MAX_LENGTH:e} to {MAX_LENGTH:e}, separated by commas)"
        )),
    }
}

impl DataArgs {
    /// `base` with every given flag applied.
    pub fn apply(&self, base: &OpenOptions) -> OpenOptions {
        let mut options = base.clone();
        if let Some(layout) = self.layout {
            options.layout = layout;
        }
        if let Some(step) = self.rat7m_frame_step {
            options.rat7m_frame_step = step;
        }
        if let Some(step) = self.h36m_test_frame_step {
            options.h36m_test_frame_step = step;
        }
        if let Some(subjects) = &self.test_subjects {
            options.test_subjects = Some(subjects.clone());
        }
        if let Some(side) = self.cube_side {
            options.cube_side = Some(side);
        }
        if let Some(centre) = self.cube_centre {
            options.cube_centre = Some(centre);
        }
        if let Some(side) = self.subject_side {
            options.subject_side = Some(side);
        }
        if let Some(tracks) = &self.tracks {
            options.tracks = Some(tracks.clone());
        }
        options
    }
}

/// A count given on the command line: a whole number, with a message for what is not.
pub fn parse_count(text: &str) -> Result<usize, String> {
    let trimmed = text.trim();
    if let Ok(n) = trimmed.parse::<usize>() {
        return Ok(n);
    }
    Err(match trimmed.parse::<f64>() {
        Ok(v) if v < 0.0 => format!("`{text}` is negative: give a whole number"),
        Ok(v) if v.fract() != 0.0 => format!("`{text}` is not a whole number"),
        Ok(_) => format!("`{text}` is too large"),
        Err(_) => format!("`{text}` is not a whole number"),
    })
}

/// A seed: a whole number from 0 to 2^64 - 1.
pub fn parse_seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| format!("`{text}` is not a seed (a whole number from 0 to 2^64 - 1)"))
}

/// The shard `--shard` names, else the Slurm array task's (said on standard error, with how
/// `command` does all of its work in one task instead), else none.
pub fn shard_or_slurm(shard: Option<run::Shard>, command: &str) -> Result<Option<run::Shard>> {
    if shard.is_some() {
        return Ok(shard);
    }
    match run::Shard::from_slurm(|name| std::env::var(name).ok()) {
        None => Ok(None),
        Some(Ok(shard)) => {
            eprintln!(
                "a Slurm array task: {command} does shard {}/{} of the work (--shard 0/1 does \
                 all of it)",
                shard.index, shard.count
            );
            Ok(Some(shard))
        }
        Some(Err(problem)) => bail!("cannot shard by the Slurm array: {problem}"),
    }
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

    #[test]
    fn cube_options_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_point("1,-2.5, 3e2").unwrap(), [1.0, -2.5, 300.0]);
        for bad in ["1,2", "1,2,3,4", "a,b,c", "1,nan,2", ""] {
            assert!(parse_point(bad).unwrap_err().contains("X,Y,Z"), "{bad}");
        }
        assert_eq!(parse_positive("750").unwrap(), 750.0);
        for bad in ["0", "-1", "inf", "big", "1e30", "1e308"] {
            assert!(parse_side(bad).unwrap_err().contains("positive"), "{bad}");
        }
        assert!(parse_side("1e30").unwrap_err().contains("out of range"));
        assert!(parse_point("1e30,0,0").is_err());
        assert_eq!(parse_step("240").unwrap(), 240);
        for bad in ["0", "1000001", "-3"] {
            assert!(parse_step(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn given_flags_replace_the_base_and_the_rest_is_kept() {
        let base = OpenOptions {
            rat7m_frame_step: 240,
            cube_side: Some(900.0),
            ..OpenOptions::default()
        };
        let args = DataArgs {
            layout: Some(Layout::Rat7m),
            test_subjects: Some(vec!["s4".into()]),
            ..DataArgs::default()
        };
        let options = args.apply(&base);
        assert_eq!(options.layout, Layout::Rat7m);
        assert_eq!(options.rat7m_frame_step, 240);
        assert_eq!(options.cube_side, Some(900.0));
        assert_eq!(options.test_subjects, Some(vec!["s4".to_string()]));
        assert_eq!(DataArgs::default().apply(&base), base);
    }
}
