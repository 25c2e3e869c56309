//! The dataset of a run reopened as it was trained: the same folder (or another one given),
//! opened with the same options (or others given), and the run's scene (its cube, units, frame
//! rate and frame gap) in place of the one the dataset derives, so that the cube a network was
//! trained in is not silently replaced. Training, prediction, the report and the labelled
//! videos all open their data here.

use crate::RunConfig;
use data::{DataError, Dataset, OpenOptions, Scene};
use std::path::Path;

/// A run's dataset: the folder, how to open it, and the scene the run keeps (`None` for a new
/// run, or one made before runs kept their scene: the dataset's own).
#[derive(Clone, Copy, Debug)]
pub struct RunData<'a> {
    /// The dataset folder.
    pub path: &'a Path,
    /// How to open it (layout, frame steps, cube options, ...).
    pub options: &'a OpenOptions,
    /// The run's scene, which replaces the one the dataset derives.
    pub scene: Option<&'a Scene>,
}

impl RunData<'_> {
    /// Opens the dataset and puts the run's scene in place of its own ([`keep_run_scene`]);
    /// the dataset's `warnings` end with the note naming both scenes when they differ.
    pub fn open(&self) -> Result<Dataset, DataError> {
        let mut dataset = Dataset::open_with(self.path, self.options)?;
        if let Some(scene) = self.scene {
            let note = keep_run_scene(&mut dataset, scene, self.options);
            dataset.warnings.extend(note);
        }
        Ok(dataset)
    }
}

impl RunConfig {
    /// The run's dataset as it was trained, with the folder `data` and the `options` in place
    /// of the run's where they are given.
    pub fn dataset<'a>(
        &'a self,
        data: Option<&'a Path>,
        options: Option<&'a OpenOptions>,
    ) -> RunData<'a> {
        RunData {
            path: data.unwrap_or(&self.data),
            options: options.unwrap_or(&self.data_options),
            scene: self.scene.as_ref(),
        }
    }
}

/// Puts the run's scene in place of the one `dataset` derived (a run keeps its cube), unless
/// `options` set the cube explicitly; returns a warning naming both when they differ.
pub fn keep_run_scene(dataset: &mut Dataset, run: &Scene, options: &OpenOptions) -> Option<String> {
    if dataset.scene == *run {
        return None;
    }
    let explicit = options.cube_side.is_some() || options.cube_centre.is_some();
    let describe = |s: &Scene| {
        format!(
            "cube centre {:?}, side {}, {} fps, gap {} s",
            s.cube_centre, s.cube_side, s.fps, s.frame_gap_s
        )
    };
    let warning = if explicit {
        format!(
            "{}: the cube options given ({}) replace the run's scene ({})",
            dataset.root.display(),
            describe(&dataset.scene),
            describe(run)
        )
    } else {
        let message = format!(
            "{}: the dataset's scene ({}) differs from the run's ({}); using the run's \
             (give --cube-centre / --cube-side to choose another)",
            dataset.root.display(),
            describe(&dataset.scene),
            describe(run)
        );
        dataset.scene = run.clone();
        message
    };
    Some(warning)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dataset(scene: Scene) -> Dataset {
        Dataset {
            root: "recordings".into(),
            layout: data::Layout::Synthetic,
            rig: geometry::Rig::new(Vec::new()).unwrap(),
            sessions: Vec::new(),
            split: None,
            scene,
            warnings: Vec::new(),
        }
    }

    fn scene(cube_side: f64) -> Scene {
        Scene {
            units: None,
            fps: 30.0,
            cube_centre: [0.0, 0.0, 100.0],
            cube_side,
            frame_gap_s: 0.5,
            subject_side: None,
        }
    }

    #[test]
    fn the_run_keeps_its_scene_unless_cube_options_are_given() {
        let (own, run) = (scene(1000.0), scene(500.0));
        let options = OpenOptions::default();
        let mut same = dataset(run.clone());
        assert_eq!(keep_run_scene(&mut same, &run, &options), None);
        let mut other = dataset(own.clone());
        let note = keep_run_scene(&mut other, &run, &options).unwrap();
        assert_eq!(other.scene, run);
        assert!(
            note.contains("recordings") && note.contains("side 1000") && note.contains("side 500"),
            "{note}"
        );
        let chosen = OpenOptions {
            cube_side: Some(1000.0),
            ..OpenOptions::default()
        };
        let mut given = dataset(own.clone());
        let note = keep_run_scene(&mut given, &run, &chosen).unwrap();
        assert_eq!(given.scene, own);
        assert!(note.contains("replace the run's scene"), "{note}");
    }
}
