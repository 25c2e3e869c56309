//! The unit of length is checked where data is opened: a calibration in metres against a
//! scene in millimetres is reported, naming the calibration and both units, never used.

mod common;

use data::{DataError, Dataset};
use geometry::calib::anipose;
use geometry::units::{LengthUnit, UnitMismatch};
use std::error::Error as _;
use std::path::Path;

/// A small synthetic dataset (`[bkind3d] units = "mm"`) at `dir/data`.
fn synthetic(dir: &Path) -> std::path::PathBuf {
    let root = dir.join("data");
    common::synth(&root, 3, true, false);
    root
}

#[test]
fn a_synthetic_dataset_opens_with_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = Dataset::open(&synthetic(dir.path())).unwrap();
    assert_eq!(dataset.scene.units, Some(LengthUnit::Millimetre));
    let calibration = dataset.sessions[0].calibration();
    assert!(calibration.ends_with("calibration/calibration.toml"));
}

#[test]
fn a_calibration_in_metres_against_a_scene_in_millimetres_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let root = synthetic(dir.path());
    let calibration = root.join(data::project::CALIBRATION);
    let millimetres = anipose::read(&calibration).unwrap();
    anipose::write(&millimetres.scaled(1e-3), &calibration).unwrap();

    let error = Dataset::open(&root).unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains(&*calibration.to_string_lossy()),
        "names the calibration: {message}"
    );
    assert!(
        message.contains("the scene is in mm")
            && message.contains("config.toml")
            && message.contains("the calibration looks like metres"),
        "names both units and where the scene's comes from: {message}"
    );
    match &error {
        DataError::Units {
            source:
                UnitMismatch::Spread {
                    unit: LengthUnit::Millimetre,
                    likely: Some(LengthUnit::Metre),
                    ..
                },
            ..
        } => {}
        other => panic!("expected a unit mismatch, got {other:?}"),
    }
    assert!(
        error.source().is_some(),
        "the mismatch is kept as the source"
    );
}

#[test]
fn a_scene_in_metres_accepts_the_metre_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let root = synthetic(dir.path());
    let calibration = root.join(data::project::CALIBRATION);
    let millimetres = anipose::read(&calibration).unwrap();
    anipose::write(&millimetres.scaled(1e-3), &calibration).unwrap();
    let config = root.join(data::project::CONFIG);
    let text = std::fs::read_to_string(&config).unwrap();
    let section = data::project::read_scene_section(&root).unwrap();
    let side = format!("cube_side = {:?}", section.cube_side);
    assert!(
        text.contains(&side) && text.contains("units = \"mm\""),
        "{text}"
    );
    let metres = text.replace("units = \"mm\"", "units = \"m\"").replace(
        &side,
        &format!("cube_side = {:?}", section.cube_side * 1e-3),
    );
    std::fs::write(&config, metres).unwrap();
    let dataset = Dataset::open(&root).unwrap();
    assert_eq!(dataset.scene.units, Some(LengthUnit::Metre));
}

#[test]
fn an_unknown_unit_is_an_error_naming_the_config() {
    let dir = tempfile::tempdir().unwrap();
    let root = synthetic(dir.path());
    let config = root.join(data::project::CONFIG);
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        text.replace("units = \"mm\"", "units = \"furlong\""),
    )
    .unwrap();
    let message = Dataset::open(&root).unwrap_err().to_string();
    assert!(
        message.contains("config.toml") && message.contains("unknown length unit \"furlong\""),
        "{message}"
    );
}
