//! Bad calibration files give errors naming the file, the section and the field.

use geometry::calib::{self, anipose, CalibError, CalibFormat};
use std::path::Path;

const GOOD: &str = r#"
[cam_0]
name = "cam_1"
size = [640, 480]
matrix = [[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]]
distortions = [-0.1, 0.01, 0.0, 0.0, 0.0]
rotation = [0.1, 0.2, 0.3]
translation = [10.0, 20.0, 1000.0]

[cam_1]
name = "cam_2"
size = [640, 480]
matrix = [[510.0, 0.0, 320.5], [0.0, 510.0, 240.5], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
rotation = [0.0, 1.0, 0.0]
translation = [0.0, 0.0, 1200.0]

[metadata]
"#;

const PATH: &str = "rig/calibration.toml";

/// The (section, field, problem) of a field error, else a panic with the error.
fn field_error(text: &str) -> (String, String, String) {
    match anipose::from_toml_str(text, Path::new(PATH)) {
        Err(error @ CalibError::Field { .. }) => {
            assert!(error.to_string().starts_with(PATH), "{error}");
            let CalibError::Field {
                section,
                field,
                problem,
                ..
            } = error
            else {
                unreachable!()
            };
            (section, field, problem)
        }
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn the_good_file_reads() {
    let rig = anipose::from_toml_str(GOOD, Path::new(PATH)).unwrap();
    assert_eq!(rig.names(), vec!["cam_1", "cam_2"]);
}

#[test]
fn a_missing_key_is_named() {
    let text = GOOD.replacen("translation = [10.0, 20.0, 1000.0]\n", "", 1);
    let (section, field, problem) = field_error(&text);
    assert_eq!(
        (section.as_str(), field.as_str(), problem.as_str()),
        ("cam_0", "translation", "missing key")
    );
}

#[test]
fn wrong_matrix_shapes_are_named() {
    let text = GOOD.replacen(
        "[0.0, 0.0, 1.0]]\ndistortions = [-0.1",
        "]\ndistortions = [-0.1",
        1,
    );
    let (section, field, problem) = field_error(&text);
    assert_eq!((section.as_str(), field.as_str()), ("cam_0", "matrix"));
    assert!(problem.contains("3x3"), "{problem}");
    let text = GOOD.replacen("rotation = [0.0, 1.0, 0.0]", "rotation = [0.0, 1.0]", 1);
    let (section, field, problem) = field_error(&text);
    assert_eq!((section.as_str(), field.as_str()), ("cam_1", "rotation"));
    assert!(problem.contains("expected 3 numbers, found 2"), "{problem}");
    let text = GOOD.replacen(
        "[-0.1, 0.01, 0.0, 0.0, 0.0]",
        "[-0.1, 0.01, 0.0, 0.0, 0.0, 0.3]",
        1,
    );
    assert_eq!(field_error(&text).1, "distortions");
    let text = GOOD.replacen("size = [640, 480]", "size = [640.5, 480]", 1);
    assert_eq!(field_error(&text).1, "size");
}

#[test]
fn non_finite_numbers_are_named() {
    let text = GOOD.replacen("[10.0, 20.0, 1000.0]", "[10.0, nan, 1000.0]", 1);
    let (_, field, problem) = field_error(&text);
    assert_eq!(field, "translation");
    assert!(problem.contains("non-finite"), "{problem}");
    let text = GOOD.replacen("[0.0, 510.0, 240.5]", "[0.0, inf, 240.5]", 1);
    assert_eq!(field_error(&text).1, "matrix");
}

#[test]
fn a_k_whose_last_row_is_not_0_0_1_is_refused() {
    let text = GOOD.replacen("[0.0, 0.0, 1.0]]", "[319.5, 239.5, 1.0]]", 1);
    let (section, field, problem) = field_error(&text);
    assert_eq!((section.as_str(), field.as_str()), ("cam_0", "matrix"));
    assert!(problem.contains("last row"), "{problem}");
}

#[test]
fn a_rotation_matrix_that_is_not_a_rotation_is_refused() {
    let text = GOOD.replacen(
        "rotation = [0.1, 0.2, 0.3]",
        "rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]",
        1,
    );
    let (_, field, problem) = field_error(&text);
    assert_eq!(field, "rotation");
    assert!(problem.contains("determinant"), "{problem}");
}

#[test]
fn duplicate_camera_names_are_refused() {
    let text = GOOD.replacen("name = \"cam_2\"", "name = \"cam_1\"", 1);
    match anipose::from_toml_str(&text, Path::new(PATH)) {
        Err(CalibError::DuplicateCamera { name, .. }) => assert_eq!(name, "cam_1"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn empty_and_cameraless_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "  \n").unwrap();
    let error = calib::load(&empty).unwrap_err();
    assert!(matches!(error, CalibError::Empty { .. }));
    assert!(error.to_string().contains("empty.toml"));
    let error = anipose::from_toml_str("[metadata]\nerror = 1.0\n", Path::new(PATH)).unwrap_err();
    assert!(matches!(error, CalibError::NoCameras { .. }), "{error}");
    let error = anipose::from_toml_str("[cam_0\nname = 1", Path::new(PATH)).unwrap_err();
    assert!(matches!(error, CalibError::Syntax { .. }), "{error}");
    assert!(
        std::error::Error::source(&error).is_some(),
        "the TOML error is kept: {error:?}"
    );
    let error = calib::load(&dir.path().join("missing.toml")).unwrap_err();
    assert!(matches!(error, CalibError::Read { .. }) && error.to_string().contains("missing.toml"));
}

#[test]
fn load_tells_anipose_from_pose2sim_and_writes_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let anipose_path = dir.path().join("calibration.toml");
    std::fs::write(&anipose_path, GOOD).unwrap();
    let calibration = calib::load(&anipose_path).unwrap();
    assert_eq!(
        (calibration.format, calibration.unit),
        (CalibFormat::Anipose, None)
    );
    let pose2sim_path = dir.path().join("Calib_board.toml");
    std::fs::write(
        &pose2sim_path,
        GOOD.replace("[metadata]", "[metadata]\nadjusted = false"),
    )
    .unwrap();
    let calibration = calib::load(&pose2sim_path).unwrap();
    assert_eq!(calibration.format, CalibFormat::Pose2Sim);
    assert_eq!(calibration.unit, Some(geometry::units::LengthUnit::Metre));
    let out = dir.path().join("out.toml");
    anipose::write(&calibration.rig, &out).unwrap();
    assert_eq!(anipose::read(&out).unwrap().names(), vec!["cam_1", "cam_2"]);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.ends_with(".tmp") || name.contains(files::TEMPORARY_MARKER)
        })
        .collect();
    assert!(leftovers.is_empty());
    let error =
        anipose::write(&calibration.rig, &dir.path().join("no/such/dir/out.toml")).unwrap_err();
    assert!(matches!(error, CalibError::Write { .. }), "{error}");
}
