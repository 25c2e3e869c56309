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

/// Puts the run's scene in place of the one `dataset` derived (a run keeps its cube), except
/// for what `options` set explicitly (`--cube-centre`, `--cube-side`, `--subject-side`, which
/// replace the run's); returns a warning naming each field that differs and by how much.
pub fn keep_run_scene(dataset: &mut Dataset, run: &Scene, options: &OpenOptions) -> Option<String> {
    let mut kept = run.clone();
    if options.cube_centre.is_some() {
        kept.cube_centre = dataset.scene.cube_centre;
    }
    if options.cube_side.is_some() {
        kept.cube_side = dataset.scene.cube_side;
    }
    if options.subject_side.is_some() {
        kept.subject_side = dataset.scene.subject_side;
    }
    let own = std::mem::replace(&mut dataset.scene, kept);
    let differences = scene_differences(&own, run);
    if differences.is_empty() {
        return None;
    }
    let given = [
        (options.cube_centre.is_some(), "--cube-centre"),
        (options.cube_side.is_some(), "--cube-side"),
        (options.subject_side.is_some(), "--subject-side"),
    ]
    .iter()
    .filter(|(set, _)| *set)
    .map(|(_, name)| *name)
    .collect::<Vec<_>>();
    let using = if given.is_empty() {
        "using the run's (give --cube-centre / --cube-side / --subject-side to choose another)"
            .to_string()
    } else {
        format!("using the run's, except {} as given", given.join(", "))
    };
    Some(format!(
        "{}: the dataset's scene differs from the run's in {}; {using}",
        dataset.root.display(),
        differences.join("; ")
    ))
}

/// Each field in which the dataset's scene `own` differs from the run's, with both values
/// and the difference (`cube side 1000 here, 500 in the run (+500)`).
pub fn scene_differences(own: &Scene, run: &Scene) -> Vec<String> {
    let number = |name: &str, here: f64, there: f64| {
        (here != there).then(|| {
            format!(
                "{name} {here} here, {there} in the run ({:+})",
                here - there
            )
        })
    };
    let mut out = Vec::new();
    if own.cube_centre != run.cube_centre {
        let offset: Vec<String> = (0..3)
            .map(|i| format!("{:+}", own.cube_centre[i] - run.cube_centre[i]))
            .collect();
        let distance = (0..3)
            .map(|i| (own.cube_centre[i] - run.cube_centre[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        out.push(format!(
            "cube centre {:?} here, {:?} in the run (off by {}, {distance:.4} apart)",
            own.cube_centre,
            run.cube_centre,
            offset.join(",")
        ));
    }
    out.extend(number("cube side", own.cube_side, run.cube_side));
    out.extend(number("frame rate (fps)", own.fps, run.fps));
    out.extend(number("frame gap (s)", own.frame_gap_s, run.frame_gap_s));
    match (own.subject_side, run.subject_side) {
        (Some(here), Some(there)) => out.extend(number("subject side", here, there)),
        (here, there) if here != there => out.push(format!(
            "subject side {} here, {} in the run",
            here.map_or("none (no tracks)".to_string(), |v| v.to_string()),
            there.map_or("none (no tracks)".to_string(), |v| v.to_string())
        )),
        _ => {}
    }
    if own.units != run.units {
        out.push(format!(
            "units {:?} here, {:?} in the run",
            own.units, run.units
        ));
    }
    out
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
            note.contains("recordings")
                && note.contains("cube side 1000 here, 500 in the run (+500)"),
            "{note}"
        );
        assert!(!note.contains("fps"), "only what differs: {note}");
        let chosen = OpenOptions {
            cube_side: Some(1000.0),
            ..OpenOptions::default()
        };
        let mut given = dataset(own.clone());
        let note = keep_run_scene(&mut given, &run, &chosen).unwrap();
        assert_eq!(given.scene, own);
        assert!(note.contains("except --cube-side as given"), "{note}");
        // A subject side given replaces the run's, and only it.
        let mut subject_run = run.clone();
        subject_run.subject_side = Some(300.0);
        let mut own_subject = own.clone();
        own_subject.subject_side = Some(450.0);
        let side_only = OpenOptions {
            subject_side: Some(450.0),
            ..OpenOptions::default()
        };
        let mut given = dataset(own_subject);
        let note = keep_run_scene(&mut given, &subject_run, &side_only).unwrap();
        assert_eq!(given.scene.subject_side, Some(450.0));
        assert_eq!(given.scene.cube_side, 500.0);
        assert!(
            note.contains("subject side 450 here, 300 in the run (+150)"),
            "{note}"
        );
    }
}
