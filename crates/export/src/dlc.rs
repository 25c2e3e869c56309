//! DeepLabCut's 3D CSV: what `deeplabcut.triangulate(..., save_as_csv=True)` writes, the
//! `df_3d` DataFrame (columns a MultiIndex `scorer` / `bodyparts` / `coords` with coords
//! `x, y, z`, rows indexed by frame) through `DataFrame.to_csv`:
//!
//! ```text
//! scorer,bkind3d,bkind3d,bkind3d,...
//! bodyparts,nose,nose,nose,...
//! coords,x,y,z,...
//! 10,1.5,-2.0,30.25,...
//! ```
//!
//! Read it with `pandas.read_csv(path, header=[0, 1, 2], index_col=0)`. Values are written as
//! pandas writes floats (Python's `repr`, which reads back exactly); a missing (NaN)
//! coordinate is an empty cell, as pandas writes NaN, and reads back as NaN; infinities are
//! `inf` / `-inf`. Names holding a comma, a quote or a line break are quoted as pandas quotes
//! them. The index column holds the sequence's frame numbers (DeepLabCut's own output numbers
//! frames from 0, its video frame index).

use crate::error::ExportError;
use crate::text::{csv_cell, python_float_repr};
use pose::PoseSequence;
use std::io::Write;
use std::path::Path;

/// Writes `poses` (world units) as a DeepLabCut-3D CSV with `scorer` as the scorer level.
///
/// Errors (nothing written): an empty scorer or joint name (pandas would read it back as
/// `Unnamed: ...`), two joints of the same name (the columns would be ambiguous), positions
/// that do not fill the frames; and any failure to write the file.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("poses_3D.csv");
/// let poses = pose::PoseSequence::new(
///     vec!["nose".into()],
///     vec![0, 1],
///     vec![[1.0, 2.5, -3.0], [f64::NAN, 0.1, 1e-5]],
/// )
/// .unwrap();
/// export::write_dlc3d_csv(&path, &poses, "bkind3d").unwrap();
/// assert_eq!(
///     std::fs::read_to_string(&path).unwrap(),
///     "scorer,bkind3d,bkind3d,bkind3d\nbodyparts,nose,nose,nose\ncoords,x,y,z\n\
///      0,1.0,2.5,-3.0\n1,,0.1,1e-05\n"
/// );
/// ```
pub fn write_dlc3d_csv(path: &Path, poses: &PoseSequence, scorer: &str) -> Result<(), ExportError> {
    let joints = poses.num_joints();
    if scorer.is_empty() {
        return Err(ExportError::invalid(path, "the scorer name is empty"));
    }
    if poses.positions.len() != poses.num_frames() * joints {
        return Err(ExportError::invalid(
            path,
            format!(
                "{} positions do not fill {} frames of {joints} joints",
                poses.positions.len(),
                poses.num_frames()
            ),
        ));
    }
    for (j, name) in poses.joint_names.iter().enumerate() {
        if name.is_empty() {
            return Err(ExportError::invalid(
                path,
                format!("joint {j} has an empty name"),
            ));
        }
        if poses.joint_names[..j].contains(name) {
            return Err(ExportError::invalid(
                path,
                format!("joint name {name:?} appears more than once"),
            ));
        }
    }
    let scorer = csv_cell(scorer);
    let names: Vec<String> = poses.joint_names.iter().map(|n| csv_cell(n)).collect();
    files::write_atomic_with(path, |out| {
        write!(out, "scorer")?;
        for _ in 0..joints * 3 {
            write!(out, ",{scorer}")?;
        }
        write!(out, "\nbodyparts")?;
        for name in &names {
            write!(out, ",{name},{name},{name}")?;
        }
        write!(out, "\ncoords")?;
        for _ in 0..joints {
            write!(out, ",x,y,z")?;
        }
        writeln!(out)?;
        for (t, frame) in poses.frames.iter().enumerate() {
            write!(out, "{frame}")?;
            for value in poses.pose(t).iter().flatten() {
                if value.is_nan() {
                    write!(out, ",")?;
                } else {
                    write!(out, ",{}", python_float_repr(*value))?;
                }
            }
            writeln!(out)?;
        }
        Ok(())
    })?;
    Ok(())
}
