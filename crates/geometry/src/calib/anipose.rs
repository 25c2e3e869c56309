//! anipose / aniposelib `calibration.toml`: one `[cam_N]` section per camera (`name`,
//! `size` = [width, height], `matrix` = K, `distortions`, `rotation` as a Rodrigues vector,
//! `translation`, optional `fisheye = true`) and an optional `[metadata]` section.
//!
//! The reader also accepts what Pose2Sim writes (4 distortions, float sizes, a 3x3 rotation).
//! World units are whatever the calibration board was measured in; the file does not say.

use crate::calib::toml_section::Section;
use crate::calib::CalibError;
use crate::rig::DuplicateCamera;
use crate::rotation::{matrix_to_rodrigues, rodrigues_to_matrix};
use crate::{Camera, Distortion, Rig};
use std::fmt::Write as _;
use std::path::Path;
use toml::{Table, Value};

/// Reads an anipose `calibration.toml`.
pub fn read(path: &Path) -> Result<Rig, CalibError> {
    let text = std::fs::read_to_string(path).map_err(|source| CalibError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    from_toml_str(&text, path)
}

/// Writes `rig` as an anipose `calibration.toml` atomically (`files::write_atomic`: a
/// temporary beside it, flushed to disk, then renamed into place).
pub fn write(rig: &Rig, path: &Path) -> Result<(), CalibError> {
    Ok(files::write_atomic(path, to_toml_string(rig).as_bytes())?)
}

/// Parses the text of an anipose calibration; `path_for_errors` only labels errors.
pub fn from_toml_str(text: &str, path_for_errors: &Path) -> Result<Rig, CalibError> {
    let table = parse_table(text, path_for_errors)?;
    rig_from_table(&table, path_for_errors)
}

/// The text of the anipose calibration of `rig`: sections `cam_0`, `cam_1`, ... in rig order.
pub fn to_toml_string(rig: &Rig) -> String {
    let mut out = String::new();
    for (i, camera) in rig.cameras().iter().enumerate() {
        let k = &camera.k;
        let rows: Vec<String> = (0..3)
            .map(|r| numbers(&[k[(r, 0)], k[(r, 1)], k[(r, 2)]]))
            .collect();
        let rotation = matrix_to_rodrigues(&camera.r);
        // Writing to a String cannot fail.
        let _ = writeln!(out, "[cam_{i}]");
        let _ = writeln!(out, "name = {}", Value::String(camera.name.clone()));
        let _ = writeln!(out, "size = [{}, {}]", camera.size[0], camera.size[1]);
        let _ = writeln!(out, "matrix = [{}]", rows.join(", "));
        let _ = writeln!(
            out,
            "distortions = {}",
            numbers(&camera.distortion.coefficients())
        );
        let _ = writeln!(out, "rotation = {}", numbers(rotation.as_slice()));
        let _ = writeln!(out, "translation = {}", numbers(camera.t.as_slice()));
        if matches!(camera.distortion, Distortion::Fisheye(_)) {
            let _ = writeln!(out, "fisheye = true");
        }
        out.push('\n');
    }
    out.push_str("[metadata]\n");
    out
}

/// A TOML array of floats, each written so that it reads back to the same f64.
fn numbers(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// Parses TOML text into a table; empty text and syntax errors are errors naming the file.
pub(crate) fn parse_table(text: &str, path: &Path) -> Result<Table, CalibError> {
    if text.trim().is_empty() {
        return Err(CalibError::Empty {
            path: path.to_path_buf(),
        });
    }
    text.parse::<Table>().map_err(|e| {
        let place = e
            .span()
            .map(|span| {
                let (line, column) = line_and_column(text, span.start);
                format!("line {line}, column {column}: ")
            })
            .unwrap_or_default();
        CalibError::Syntax {
            path: path.to_path_buf(),
            problem: format!("not valid TOML: {place}{}", e.message().trim_end()),
            source: Some(Box::new(e)),
        }
    })
}

/// The 1-based line and column (in characters) of byte `offset` of `text` (clamped to the
/// text, and to the character boundary at or before it).
pub(crate) fn line_and_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// The camera sections of a parsed calibration: every table except `[metadata]`.
pub(crate) fn camera_sections<'a>(table: &'a Table, path: &'a Path) -> Vec<Section<'a>> {
    table
        .iter()
        .filter(|(key, _)| key.as_str() != "metadata")
        .filter_map(|(key, value)| {
            value.as_table().map(|t| Section {
                path,
                name: key,
                table: t,
            })
        })
        .collect()
}

/// Builds and validates the rig of a parsed anipose / Pose2Sim calibration.
pub(crate) fn rig_from_table(table: &Table, path: &Path) -> Result<Rig, CalibError> {
    let cameras = camera_sections(table, path)
        .iter()
        .map(camera_from_section)
        .collect::<Result<Vec<_>, _>>()?;
    if cameras.is_empty() {
        return Err(CalibError::NoCameras {
            path: path.to_path_buf(),
            hint: "expected [cam_N] tables with name, size, matrix, distortions, rotation, translation".into(),
        });
    }
    Rig::new(cameras).map_err(|DuplicateCamera(name)| CalibError::DuplicateCamera {
        path: path.to_path_buf(),
        name,
    })
}

fn camera_from_section(section: &Section) -> Result<Camera, CalibError> {
    let fisheye = section.flag("fisheye")?.unwrap_or(false);
    let coefficients = section.numbers("distortions", 0..=if fisheye { 4 } else { 5 })?;
    let distortion = if fisheye {
        let mut k = [0.0; 4];
        k[..coefficients.len()].copy_from_slice(&coefficients);
        Distortion::Fisheye(k)
    } else {
        let mut k = [0.0; 5];
        k[..coefficients.len()].copy_from_slice(&coefficients);
        Distortion::Pinhole(k)
    };
    let r = match section.get("rotation")? {
        Value::Array(items) if items.len() == 3 && items.iter().all(|v| v.is_array()) => {
            section.matrix3("rotation")?
        }
        _ => rodrigues_to_matrix(&section.vector3("rotation")?),
    };
    let camera = Camera {
        name: section.camera_name()?,
        size: section.size("size")?,
        k: section.matrix3("matrix")?,
        distortion,
        r,
        t: section.vector3("translation")?,
    };
    camera.validate().map_err(|e| match e {
        crate::GeometryError::InvalidCamera { field, problem, .. } => {
            section.error(toml_field_of(field), problem)
        }
    })?;
    Ok(camera)
}

/// The anipose key holding a `Camera` field.
fn toml_field_of(camera_field: &str) -> &str {
    match camera_field {
        "k" => "matrix",
        "r" => "rotation",
        "t" => "translation",
        "distortion" => "distortions",
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ANIPOSELIB: &str = r#"
[cam_0]
name = "A"
size = [ 1280, 1024,]
matrix = [ [ 1000.5, 0.0, 639.5,], [ 0.0, 1001.0, 511.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.21, 0.04, 0.001, -0.002, 0.0,]
rotation = [ 0.1, -0.2, 0.3,]
translation = [ 10.0, -20.0, 1500.0,]

[cam_1]
name = "B"
size = [ 1280, 1024,]
matrix = [ [ 800.0, 0.0, 640.0,], [ 0.0, 800.0, 512.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ 0.05, -0.01, 0.002, 0.0003,]
rotation = [ 0.0, 1.5, 0.0,]
translation = [ 0.0, 0.0, 1200.0,]
fisheye = true

[metadata]
adjusted = false
error = 0.41
"#;

    #[test]
    fn reads_what_aniposelib_writes() {
        let rig = from_toml_str(ANIPOSELIB, Path::new("calibration.toml")).unwrap();
        assert_eq!(rig.names(), vec!["A", "B"]);
        let a = rig.get("A").unwrap();
        assert_eq!(a.size, [1280, 1024]);
        assert_eq!(a.k[(1, 1)], 1001.0);
        assert_eq!(
            a.distortion,
            Distortion::Pinhole([-0.21, 0.04, 0.001, -0.002, 0.0])
        );
        assert_eq!(a.t.z, 1500.0);
        let b = rig.get("B").unwrap();
        assert_eq!(
            b.distortion,
            Distortion::Fisheye([0.05, -0.01, 0.002, 0.0003])
        );
    }

    #[test]
    fn syntax_errors_give_the_line_and_column() {
        let text = "[cam_0]\nname = \"A\"\nsize = [1, 2\nmatrix = 3\n";
        let error = from_toml_str(text, Path::new("calibration.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("calibration.toml: not valid TOML: line 3, column")
                || error.starts_with("calibration.toml: not valid TOML: line 4, column"),
            "{error}"
        );
        assert_eq!(line_and_column("ab\ncdé\nx", 7), (2, 4));
        assert_eq!(line_and_column("ab", 99), (1, 3));
    }

    #[test]
    fn write_then_read_round_trips() {
        let path = Path::new("calibration.toml");
        let rig = from_toml_str(ANIPOSELIB, path).unwrap();
        let text = to_toml_string(&rig);
        assert!(text.contains("fisheye = true"));
        let back = from_toml_str(&text, path).unwrap();
        for (a, b) in rig.cameras().iter().zip(back.cameras()) {
            assert_eq!(
                (&a.name, a.size, a.k, a.distortion, a.t),
                (&b.name, b.size, b.k, b.distortion, b.t)
            );
            assert!((a.r - b.r).norm() < 1e-15);
        }
    }
}
