//! Arguments several commands share: the device, the dataset-opening flags laid over the
//! options a run was trained with, and `WIDTHxHEIGHT` sizes.

use anyhow::{bail, Context, Result};
use data::{Layout, OpenOptions};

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

/// How to open `--data` (every flag left out keeps the run's, or the default, value).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct DataArgs {
    /// Dataset layout: auto, synthetic, anipose, rat7m or h36m.
    #[arg(long)]
    pub layout: Option<Layout>,
    /// Rat7M: keep every n-th mocap sample (the paper evaluates every 240th).
    #[arg(long, value_name = "N")]
    pub rat7m_frame_step: Option<usize>,
    /// Human3.6M: keep every n-th frame of the test subjects (the paper: 16).
    #[arg(long, value_name = "N")]
    pub h36m_test_frame_step: Option<usize>,
    /// Subjects of the test split for Rat7M / Human3.6M, comma-separated (default: the paper's).
    #[arg(long, value_delimiter = ',', value_name = "S,S")]
    pub test_subjects: Option<Vec<String>>,
    /// Side of the reconstruction cube in world units, where the layout does not give one.
    #[arg(long, value_name = "SIDE")]
    pub cube_side: Option<f64>,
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
        options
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
