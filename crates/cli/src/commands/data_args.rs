//! The dataset-opening flags shared by `train`, `predict`, `evaluate`, `report` and
//! `data info` (`--layout`, Rat7M / Human3.6M subsampling, test subjects, cube side), laid
//! over the options a run was trained with.

use data::{Layout, OpenOptions};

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
