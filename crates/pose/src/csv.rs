//! Pose CSVs, the one home of their parsing: the ground-truth layout (`frame`, then
//! `<joint>_x,<joint>_y,<joint>_z`) and anipose's pose-3d layout (`<kp>_x,_y,_z,_error,_ncams,
//! _score` per keypoint, `M_ij`, `center_i`, `fnum`), which anipose and keypoint-MoSeq read.

use crate::error::{write_atomically, FormatError};
use crate::sequence::PoseSequence;
use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::path::Path;

/// An anipose pose-3d table: keypoints plus per-keypoint quality columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose3d {
    /// Keypoints (world units) and frame numbers (`fnum`).
    pub poses: PoseSequence,
    /// `<kp>_error`, `[T * J]`: for bkind3d, the mean reprojection distance in pixels between
    /// the projected keypoint and the per-view 2D heatmap peak; NaN when unknown.
    pub error: Vec<f64>,
    /// `<kp>_ncams`, `[T * J]`: number of views that saw the keypoint.
    pub ncams: Vec<u32>,
    /// `<kp>_score`, `[T * J]`: confidence in [0, 1]; NaN when unknown.
    pub score: Vec<f64>,
}

/// Reads a pose CSV of either layout: the frame column is `frame` or `fnum`, the joints are
/// the `<name>_x` columns (in order), each with its `<name>_y` and `<name>_z`; other columns
/// are ignored. A repeated column, or a joint missing one of its three coordinate columns, is
/// an error (line 1). Empty cells and `NaN` are missing values.
pub fn read_pose_csv(path: &Path) -> Result<PoseSequence, FormatError> {
    Ok(read_pose3d_csv(path)?.poses)
}

/// Reads a pose CSV with its `_error`, `_ncams` and `_score` columns (NaN, 0 and NaN where a
/// column is absent).
pub fn read_pose3d_csv(path: &Path) -> Result<Pose3d, FormatError> {
    let text = fs::read_to_string(path).map_err(|e| FormatError::io(path, e))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| FormatError::invalid(path, "empty file: no header line"))?;
    let columns: Vec<&str> = header.split(',').map(unquote).collect();
    let header_error = |problem: String| FormatError::Line {
        path: path.to_path_buf(),
        line: header_line + 1,
        problem,
    };
    let mut position: HashMap<&str, usize> = HashMap::with_capacity(columns.len());
    for (i, &column) in columns.iter().enumerate() {
        if let Some(first) = position.insert(column, i) {
            return Err(header_error(format!(
                "header: column {column:?} appears twice (columns {} and {})",
                first + 1,
                i + 1
            )));
        }
    }
    let incomplete = incomplete_joint(&columns, &position);
    let frame_column = ["frame", "fnum"]
        .iter()
        .find_map(|name| position.get(name).copied())
        .ok_or_else(|| FormatError::invalid(path, "no frame column (`frame` or `fnum`)"))?;
    let mut joint_names = Vec::new();
    let mut coordinate_columns = Vec::new();
    let mut extra_columns = Vec::new();
    for name in columns.iter().filter_map(|c| c.strip_suffix("_x")) {
        let column = |suffix: &str| position.get(format!("{name}{suffix}").as_str()).copied();
        if let (Some(x), Some(y), Some(z)) = (column("_x"), column("_y"), column("_z")) {
            joint_names.push(name.to_string());
            coordinate_columns.push([x, y, z]);
            extra_columns.push([column("_error"), column("_ncams"), column("_score")]);
        }
    }
    match incomplete {
        Some(problem) if joint_names.is_empty() => {
            return Err(header_error(format!(
                "no joint columns (`<name>_x`, `<name>_y`, `<name>_z`): {problem}"
            )))
        }
        Some(problem) => return Err(header_error(format!("header: {problem}"))),
        None if joint_names.is_empty() => {
            return Err(FormatError::invalid(
                path,
                "no joint columns (`<name>_x`, `<name>_y`, `<name>_z`)",
            ))
        }
        None => {}
    }
    let (mut frames, mut positions, mut error, mut ncams, mut score) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut cells: Vec<&str> = Vec::with_capacity(columns.len());
    for (index, line) in lines {
        let line_error = |problem: String| FormatError::Line {
            path: path.to_path_buf(),
            line: index + 1,
            problem,
        };
        cells.clear();
        cells.extend(line.split(',').map(unquote));
        if cells.len() != columns.len() {
            return Err(line_error(format!(
                "{} cells, the header has {} columns",
                cells.len(),
                columns.len()
            )));
        }
        let number = |column: usize| -> Result<f64, FormatError> {
            let cell = cells[column];
            if cell.is_empty() {
                return Ok(f64::NAN);
            }
            cell.parse().map_err(|_| {
                line_error(format!(
                    "{:?} in column {:?} is not a number",
                    cell, columns[column]
                ))
            })
        };
        let frame = number(frame_column)?;
        if !(frame >= 0.0 && frame.fract() == 0.0 && frame < 2f64.powi(53)) {
            return Err(line_error(format!(
                "frame number {:?} is not a non-negative integer",
                cells[frame_column]
            )));
        }
        frames.push(frame as usize);
        for (xyz, extra) in coordinate_columns.iter().zip(&extra_columns) {
            positions.push([number(xyz[0])?, number(xyz[1])?, number(xyz[2])?]);
            let optional = |c: Option<usize>| c.map_or(Ok(f64::NAN), number);
            error.push(optional(extra[0])?);
            let cams = optional(extra[1])?;
            ncams.push(if cams.is_finite() && cams >= 0.0 {
                cams.round() as u32
            } else {
                0
            });
            score.push(optional(extra[2])?);
        }
    }
    let poses =
        PoseSequence::new(joint_names, frames, positions).map_err(|source| FormatError::Shape {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(Pose3d {
        poses,
        error,
        ncams,
        score,
    })
}

/// Writes the ground-truth layout: `frame,<joint>_x,<joint>_y,<joint>_z,...` (values with
/// round-trip precision, missing values as `NaN`).
pub fn write_pose_csv(path: &Path, poses: &PoseSequence) -> Result<(), FormatError> {
    check_names(path, poses)?;
    write_atomically(path, |out| {
        write!(out, "frame")?;
        for name in &poses.joint_names {
            write!(out, ",{name}_x,{name}_y,{name}_z")?;
        }
        writeln!(out)?;
        for (t, frame) in poses.frames.iter().enumerate() {
            write!(out, "{frame}")?;
            for p in poses.pose(t) {
                write!(out, ",{},{},{}", p[0], p[1], p[2])?;
            }
            writeln!(out)?;
        }
        Ok(())
    })
}

/// Writes anipose's pose-3d layout: per keypoint `_x,_y,_z,_error,_ncams,_score`, then the
/// alignment `M_00..M_22` (identity: coordinates are already in the calibration's world frame)
/// and `center_0..2` (zero), then `fnum`.
pub fn write_pose3d_csv(path: &Path, table: &Pose3d) -> Result<(), FormatError> {
    let poses = &table.poses;
    let n = poses.positions.len();
    if table.error.len() != n || table.ncams.len() != n || table.score.len() != n {
        return Err(FormatError::invalid(
            path,
            "error, ncams and score must have T * J values",
        ));
    }
    check_names(path, poses)?;
    write_atomically(path, |out| {
        for name in &poses.joint_names {
            write!(
                out,
                "{name}_x,{name}_y,{name}_z,{name}_error,{name}_ncams,{name}_score,"
            )?;
        }
        for i in 0..3 {
            for j in 0..3 {
                write!(out, "M_{i}{j},")?;
            }
        }
        writeln!(out, "center_0,center_1,center_2,fnum")?;
        let joints = poses.num_joints();
        for (t, frame) in poses.frames.iter().enumerate() {
            for (j, p) in poses.pose(t).iter().enumerate() {
                let k = t * joints + j;
                write!(
                    out,
                    "{},{},{},{},{},{},",
                    p[0], p[1], p[2], table.error[k], table.ncams[k], table.score[k]
                )?;
            }
            for i in 0..3 {
                for j in 0..3 {
                    write!(out, "{},", if i == j { 1.0 } else { 0.0 })?;
                }
            }
            writeln!(out, "0.0,0.0,0.0,{frame}")?;
        }
        Ok(())
    })
}

/// The first joint stem with a `_x`, `_y` or `_z` column but not all three, said as a
/// problem: a joint with a coordinate column missing is an error naming it, never a joint
/// silently dropped.
fn incomplete_joint(columns: &[&str], position: &HashMap<&str, usize>) -> Option<String> {
    columns.iter().find_map(|column| {
        let stem = ["_x", "_y", "_z"]
            .iter()
            .find_map(|suffix| column.strip_suffix(suffix))?;
        let missing: Vec<String> = ["_x", "_y", "_z"]
            .iter()
            .map(|suffix| format!("{stem}{suffix}"))
            .filter(|name| !position.contains_key(name.as_str()))
            .collect();
        (!missing.is_empty()).then(|| {
            format!(
                "joint {stem:?} has column {column:?} but no {} (every joint needs \
                 `<joint>_x`, `<joint>_y` and `<joint>_z`)",
                missing.join(" or ")
            )
        })
    })
}

/// Joint names must be usable as CSV column stems.
fn check_names(path: &Path, poses: &PoseSequence) -> Result<(), FormatError> {
    match poses
        .joint_names
        .iter()
        .find(|n| n.trim().is_empty() || n.contains([',', '"', '\n', '\r']))
    {
        Some(name) => Err(FormatError::invalid(
            path,
            format!("joint name {name:?} cannot be a CSV column"),
        )),
        None => Ok(()),
    }
}

/// A cell without surrounding whitespace and double quotes.
fn unquote(cell: &str) -> &str {
    let cell = cell.trim();
    cell.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .unwrap_or(cell)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(text: &str) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s1.csv");
        std::fs::write(&path, text).unwrap();
        read_pose_csv(&path).unwrap_err().to_string()
    }

    #[test]
    fn a_joint_missing_a_coordinate_column_is_an_error_naming_it() {
        let error = error_of("frame,a_x,a_y,a_z,neck_x,neck_z\n0,1,2,3,4,5\n");
        assert!(
            error.contains("s1.csv: line 1")
                && error.contains("joint \"neck\"")
                && error.contains("neck_y"),
            "{error}"
        );
        let error = error_of("frame,a_y,a_z,b_x,b_y,b_z\n0,1,2,3,4,5\n");
        assert!(error.contains("a_x"), "{error}");
    }

    #[test]
    fn a_repeated_column_is_an_error_naming_it() {
        let error = error_of("frame,a_x,a_y,a_z,a_x\n0,1,2,3,4\n");
        assert!(
            error.contains("line 1") && error.contains("\"a_x\" appears twice"),
            "{error}"
        );
        let error = error_of("frame,frame,a_x,a_y,a_z\n0,0,1,2,3\n");
        assert!(error.contains("\"frame\" appears twice"), "{error}");
    }
}
