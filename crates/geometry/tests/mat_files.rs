//! The MAT v5 reader on files written by scipy.io.savemat (compressed and not), and the
//! DANNCE / Rat7M calibration readers against OpenCV's projections of the same cameras.

use geometry::calib::{self, CalibError, CalibFormat, LoadOptions};
use geometry::matv5::{self, MatError, NumericClass, Value};
use geometry::Camera;
use nalgebra::{Matrix3, Point3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn numbers<'a>(file: &'a matv5::MatFile, name: &str) -> &'a matv5::Numeric {
    file.get(name)
        .and_then(Value::as_numeric)
        .unwrap_or_else(|| panic!("{name}"))
}

#[test]
fn every_value_kind_decodes_compressed_or_not() {
    for name in ["matv5_types.mat", "matv5_types_compressed.mat"] {
        let file = matv5::read(&fixture(name)).unwrap();
        let m23 = numbers(&file, "m23");
        assert_eq!(
            (m23.class, m23.dims.as_slice()),
            (NumericClass::Double, &[2, 3][..])
        );
        assert_eq!(m23.real, vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0]);
        assert_eq!(m23.at(1, 2), Some(6.0));
        assert_eq!(numbers(&file, "single").real, vec![0.25, -1.5]);
        assert_eq!(numbers(&file, "single").class, NumericClass::Single);
        assert_eq!(numbers(&file, "i16").real, vec![-300.0, 7.0]);
        assert_eq!(numbers(&file, "u8").real, vec![0.0, 200.0, 255.0]);
        assert_eq!(numbers(&file, "i64").real, vec![-(2f64.powi(40))]);
        let flag = numbers(&file, "flag");
        assert!(flag.logical);
        assert_eq!(flag.real, vec![1.0, 0.0]);
        assert_eq!(
            file.get("word").and_then(Value::as_string).unwrap(),
            "héllo"
        );
        assert_eq!(
            file.get("rows").and_then(Value::as_string).unwrap(),
            "ab\ncd"
        );
        let cells = file.get("cells").and_then(Value::as_cell).unwrap();
        assert_eq!(cells.dims, vec![1, 2]);
        assert_eq!(cells.cells[0].as_numeric().unwrap().real, vec![1.5, -2.0]);
        assert_eq!(cells.cells[1].as_string().unwrap(), "text");
        let inner = file.get("inner").and_then(Value::as_struct).unwrap();
        let deep = inner.field("deep").and_then(Value::as_struct).unwrap();
        assert_eq!(
            deep.field("value")
                .and_then(Value::as_numeric)
                .unwrap()
                .real,
            vec![42.0]
        );
        let records = file.get("records").and_then(Value::as_struct).unwrap();
        assert_eq!((records.len(), records.dims.as_slice()), (2, &[1, 2][..]));
        assert_eq!(
            records.field_of(1, "b").and_then(Value::as_string).unwrap(),
            "second"
        );
        assert_eq!(
            records
                .field_of(1, "a")
                .and_then(Value::as_numeric)
                .unwrap()
                .real,
            vec![2.0, 3.0]
        );
        assert!(records.field("a").is_none(), "field() is for 1x1 structs");
        let z = numbers(&file, "z");
        assert_eq!(
            (z.real.clone(), z.imag.clone()),
            (vec![1.0, 0.0], Some(vec![2.0, -3.5]))
        );
        assert!(numbers(&file, "nothing").is_empty());
        let cube = numbers(&file, "cube");
        assert_eq!(cube.dims, vec![2, 3, 4]);
        // numpy C-order value 12 i + 4 j + k sits at MATLAB column-major index i + 2 j + 6 k.
        assert_eq!(
            (cube.real[1], cube.real[2], cube.real[6], cube.real[23]),
            (12.0, 4.0, 1.0, 23.0)
        );
    }
}

#[derive(Deserialize)]
struct ExpectedCamera {
    name: String,
    k: [[f64; 3]; 3],
    distortion: Vec<f64>,
    r: [[f64; 3]; 3],
    t: [f64; 3],
}

#[derive(Deserialize)]
struct Expected {
    cameras: Vec<ExpectedCamera>,
    points: Vec<[f64; 3]>,
    pixels: std::collections::HashMap<String, Vec<[f64; 2]>>,
}

fn check_against_opencv(camera: &Camera, expected: &Expected) {
    let truth = expected
        .cameras
        .iter()
        .find(|c| c.name == camera.name)
        .unwrap();
    let matrix = |m: &[[f64; 3]; 3]| Matrix3::from_fn(|i, j| m[i][j]);
    assert!(
        (camera.k - matrix(&truth.k)).amax() < 1e-12,
        "{}",
        camera.name
    );
    assert!(
        (camera.r - matrix(&truth.r)).amax() < 1e-12,
        "{}",
        camera.name
    );
    assert!((camera.t - nalgebra::Vector3::from(truth.t)).amax() < 1e-9);
    assert_eq!(camera.distortion.coefficients(), truth.distortion);
    for (point, pixel) in expected.points.iter().zip(&expected.pixels[&camera.name]) {
        let p = camera.project(&Point3::from(*point)).unwrap();
        assert!((p.x - pixel[0]).abs() < 1e-6 * pixel[0].abs().max(1.0));
        assert!((p.y - pixel[1]).abs() < 1e-6 * pixel[1].abs().max(1.0));
    }
}

fn expected() -> Expected {
    serde_json::from_str(include_str!("fixtures/mat_expected.json")).unwrap()
}

#[test]
fn dannce_params_read_with_names_and_transposes() {
    let options = LoadOptions {
        image_size: Some([1328, 1048]),
    };
    for name in ["dannce_like.mat", "dannce_like_compressed.mat"] {
        let calibration = calib::load_with(&fixture(name), &options).unwrap();
        assert_eq!(calibration.format, CalibFormat::Dannce);
        assert_eq!(calibration.unit, None);
        assert_eq!(
            calibration.rig.names(),
            vec!["Camera1", "Camera2", "Camera3"]
        );
        for camera in calibration.rig.cameras() {
            assert_eq!(camera.size, [1328, 1048]);
            check_against_opencv(camera, &expected());
        }
    }
}

#[test]
fn rat7m_cameras_are_matched_by_field_name() {
    let options = LoadOptions {
        image_size: Some([1328, 1048]),
    };
    for name in ["rat7m_like.mat", "rat7m_like_compressed.mat"] {
        let path = fixture(name);
        let raw = matv5::read(&path).unwrap();
        let cameras = raw.get("cameras").and_then(Value::as_struct).unwrap();
        assert_eq!(cameras.field_names, vec!["Camera3", "Camera2", "Camera1"]);
        let mocap = raw.get("mocap").and_then(Value::as_struct).unwrap();
        let spine = mocap.field("SpineM").and_then(Value::as_numeric).unwrap();
        assert_eq!(spine.dims, vec![10, 3]);
        assert!(spine.real.iter().all(|v| v.is_nan()));
        let calibration = calib::load_with(&path, &options).unwrap();
        assert_eq!(calibration.format, CalibFormat::Rat7m);
        assert_eq!(
            calibration.rig.names(),
            vec!["Camera1", "Camera2", "Camera3"]
        );
        for camera in calibration.rig.cameras() {
            check_against_opencv(camera, &expected());
        }
    }
}

#[test]
fn matlab_formats_need_the_image_size() {
    for name in ["dannce_like.mat", "rat7m_like_compressed.mat"] {
        let error = calib::load(&fixture(name)).unwrap_err();
        assert!(
            matches!(error, CalibError::NeedsImageSize { .. }),
            "{error}"
        );
        assert!(error.to_string().contains(name) && error.to_string().contains("--size"));
    }
}

#[test]
fn every_truncation_is_an_error_never_a_panic() {
    for name in [
        "rat7m_like.mat",
        "rat7m_like_compressed.mat",
        "matv5_types.mat",
        "matv5_types_compressed.mat",
    ] {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let whole = matv5::parse(&bytes, Path::new(name)).unwrap();
        for length in 0..bytes.len() {
            match matv5::parse(&bytes[..length], Path::new(name)) {
                Err(MatError::Format { path, problem, .. }) => {
                    assert_eq!(path, Path::new(name));
                    assert!(!problem.is_empty());
                }
                Err(other) => panic!("{other}"),
                // A cut between top-level variables leaves a valid, shorter file (MAT files
                // carry no count); a cut inside one never yields a wrong value.
                Ok(file) => {
                    let n = file.variables.len();
                    assert_eq!(
                        file.variables[..],
                        whole.variables[..n],
                        "{name}: prefix {length}"
                    );
                    assert!(n < whole.variables.len() || length + 8 > bytes.len());
                }
            }
        }
    }
}

#[test]
fn a_truncated_calibration_file_names_the_file() {
    let bytes = std::fs::read(fixture("dannce_like_compressed.mat")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut_dannce.mat");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let error = calib::load(&path).unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("cut_dannce.mat") && message.contains("truncated"),
        "{message}"
    );
}

#[test]
fn bad_mat_calibrations_name_the_camera_and_field() {
    let options = LoadOptions {
        image_size: Some([640, 480]),
    };
    let error = calib::load_with(&fixture("bad_dannce_k_shape.mat"), &options).unwrap_err();
    match &error {
        CalibError::Field {
            section,
            field,
            problem,
            ..
        } => {
            assert_eq!((section.as_str(), field.as_str()), ("params{2}", "K"));
            assert!(problem.contains("3x3"), "{problem}");
        }
        other => panic!("{other}"),
    }
    let error = calib::load_with(&fixture("bad_rat7m_missing_field.mat"), &options).unwrap_err();
    match &error {
        CalibError::Field { section, field, .. } => {
            assert_eq!(
                (section.as_str(), field.as_str()),
                ("cameras.Camera2", "rotationMatrix")
            );
        }
        other => panic!("{other}"),
    }
    assert!(error
        .to_string()
        .starts_with(&fixture("bad_rat7m_missing_field.mat").display().to_string()));
}

#[test]
fn v73_and_foreign_files_are_refused_clearly() {
    let mut bytes = std::fs::read(fixture("matv5_types.mat")).unwrap();
    bytes[124..126].copy_from_slice(&0x0200u16.to_le_bytes());
    let error = matv5::parse(&bytes, Path::new("new.mat")).unwrap_err();
    assert!(error.to_string().contains("v7.3"), "{error}");
    let error = calib::load(&fixture("opencv_vectors.json")).unwrap_err();
    assert!(matches!(error, CalibError::Syntax { .. }), "{error}");
}
