//! `bkind3d data info DIR [--layout L ...] [--picture cube.png]`: what a dataset folder holds
//! (layout, sessions, cameras, frame counts, resolution, fps, ground truth, the scene and its
//! reconstruction cube) and every problem found, with a progress bar over the files whose
//! frames are checked; `--picture` draws the cube over a frame of every view, `--cameras`
//! adds `calib check`'s table.

use crate::args::DataArgs;
use anyhow::{bail, Context, Result};
use data::cube::cube_picture;
use data::info::inspect_with;
use data::{Dataset, OpenOptions};
use std::path::PathBuf;

/// Dataset subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print sessions, cameras, frame counts, resolution, fps, ground truth and problems.
    Info {
        /// The dataset folder.
        dir: PathBuf,
        #[command(flatten)]
        data_args: DataArgs,
        /// Fail (exit status 1) on warnings too (errors, what training would refuse, always
        /// fail).
        #[arg(long)]
        strict: bool,
        /// Also draw the reconstruction cube (its edges and centre) and the true joints over a
        /// frame of every view into this PNG.
        #[arg(long, value_name = "FILE.png")]
        picture: Option<PathBuf>,
        /// The session of the picture (default: the first).
        #[arg(long, requires = "picture")]
        session: Option<String>,
        /// The frame of the picture (default: 0).
        #[arg(long, default_value_t = 0, requires = "picture")]
        frame: usize,
        /// Also check the cameras against each other on the videos, as `bkind3d calib
        /// check` does (300 frames of each session; about a minute for 8 sessions).
        #[arg(long)]
        cameras: bool,
    },
}

/// Runs a dataset subcommand.
pub fn run(command: Command) -> Result<()> {
    let Command::Info {
        dir,
        data_args,
        strict,
        picture,
        session,
        frame,
        cameras,
    } = command;
    let options = data_args.apply(&OpenOptions::default());
    let mut bar = crate::progress::callback("checking frames", "files");
    let report = inspect_with(&dir, &options, &mut bar);
    print!("{report}");
    if report.layout.is_none() {
        bail!("{}: could not be read as a dataset", dir.display());
    }
    if report.errors > 0 {
        bail!(
            "{}: {} problem(s) that training would refuse (listed above as errors)",
            dir.display(),
            report.errors
        );
    }
    if let Some(path) = picture {
        let dataset = Dataset::open_with(&dir, &options)?;
        let index = match &session {
            None => 0,
            Some(name) => dataset
                .sessions
                .iter()
                .position(|s| &s.name == name)
                .with_context(|| format!("{}: no session {name}", dir.display()))?,
        };
        let frames = dataset.sessions[index].frame_count;
        if frame >= frames {
            bail!(
                "--frame {frame}: session {} has {frames} frames",
                dataset.sessions[index].name
            );
        }
        let drawn = cube_picture(&dataset, &dataset.scene, index, frame)?;
        draw::save_png(&drawn.image, &path)?;
        eprintln!(
            "wrote {}: the cube over frame {frame} of session {}",
            path.display(),
            dataset.sessions[index].name
        );
    }
    if cameras {
        let observe = crate::commands::calib_check::Observe {
            data: dir.clone(),
            frames: crate::commands::calib_check::FRAMES,
            data_args: data_args.clone(),
        };
        print!("{}", crate::commands::calib_check::check_table(&observe)?);
    }
    if strict && !report.problems.is_empty() {
        bail!(
            "{}: {} warning(s) found (--strict)",
            dir.display(),
            report.problems.len()
        );
    }
    Ok(())
}
