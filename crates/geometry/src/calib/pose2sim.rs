//! Pose2Sim `Calib*.toml`: the anipose layout with sections named after the cameras,
//! 4 distortions `[k1, k2, p1, p2]`, `fisheye = false` written out, and world units in metres
//! by definition.

use crate::calib::anipose::{camera_sections, parse_table, rig_from_table};
use crate::calib::CalibError;
use crate::units::LengthUnit;
use crate::Rig;
use std::path::Path;
use toml::{Table, Value};

/// Pose2Sim calibrations are in metres.
pub const UNIT: LengthUnit = LengthUnit::Metre;

/// Reads a Pose2Sim calibration (its world unit is [`UNIT`]).
pub fn read(path: &Path) -> Result<Rig, CalibError> {
    let text = std::fs::read_to_string(path).map_err(|source| CalibError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    rig_from_table(&parse_table(&text, path)?, path)
}

/// True for what Pose2Sim writes and aniposelib does not: an explicit `fisheye = false` in a
/// camera section, or a file named `Calib_*.toml`.
pub fn looks_like_pose2sim(table: &Table, path: &Path) -> bool {
    let named = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().starts_with("calib_"));
    named
        || camera_sections(table, path)
            .iter()
            .any(|s| s.table.get("fisheye") == Some(&Value::Boolean(false)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Distortion;

    const POSE2SIM: &str = r#"
[cam_01]
name = "cam_01"
size = [ 1920.0, 1080.0]
matrix = [ [ 1206.8, 0.0, 959.5], [ 0.0, 1206.8, 539.5], [ 0.0, 0.0, 1.0]]
distortions = [ -0.046, 0.0029, 0.0001, -0.0002]
rotation = [ 1.27, -0.61, 0.37]
translation = [ 0.61, 0.44, 4.41]
fisheye = false

[cam_02]
name = "cam_02"
size = [ 1920.0, 1080.0]
matrix = [ [ 1201.5, 0.0, 959.5], [ 0.0, 1201.5, 539.5], [ 0.0, 0.0, 1.0]]
distortions = [ -0.05, 0.004, 0.0, 0.0]
rotation = [ 1.1, 0.72, -0.45]
translation = [ -0.2, 0.5, 4.0]
fisheye = false

[metadata]
adjusted = false
error = 0.0
"#;

    #[test]
    fn reads_float_sizes_and_four_distortions() {
        let path = Path::new("Calib_board.toml");
        let table = parse_table(POSE2SIM, path).unwrap();
        assert!(looks_like_pose2sim(&table, Path::new("anything.toml")));
        let rig = rig_from_table(&table, path).unwrap();
        assert_eq!(rig.names(), vec!["cam_01", "cam_02"]);
        let camera = rig.get("cam_01").unwrap();
        assert_eq!(camera.size, [1920, 1080]);
        assert_eq!(
            camera.distortion,
            Distortion::Pinhole([-0.046, 0.0029, 0.0001, -0.0002, 0.0])
        );
    }

    #[test]
    fn aniposelib_files_are_not_taken_for_pose2sim() {
        let text = POSE2SIM.replace("fisheye = false\n", "");
        let table = parse_table(&text, Path::new("calibration.toml")).unwrap();
        assert!(!looks_like_pose2sim(&table, Path::new("calibration.toml")));
    }
}
