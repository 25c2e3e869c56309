//! The DeepLabCut-3D CSV writer against what pandas 3.1.2 read from a file it wrote with the
//! same inputs (tests/fixtures/dlc3d_checked.json and dlc3d.csv, by tools/check_exports.py).

mod common;

use common::{assert_same, fixture, fixtures, float};
use export::{python_float_repr, write_dlc3d_csv, ExportError};
use pose::PoseSequence;
use serde_json::{json, Value};

#[test]
fn the_file_is_byte_for_byte_the_one_pandas_read_and_rewrote() {
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample_3D.csv");
    write_dlc3d_csv(&path, &sample.poses, "bkind3d").unwrap();
    let ours = std::fs::read_to_string(&path).unwrap();
    let checked = std::fs::read_to_string(fixtures().join("dlc3d.csv")).unwrap();
    assert_eq!(ours, checked);

    let read = &fixture("dlc3d_checked.json")["read"];
    assert_eq!(
        read["read_call"],
        "pd.read_csv(path, header=[0, 1, 2], index_col=0)"
    );
    assert_eq!(read["to_csv_identical"], true);
    assert_eq!(
        read["column_names"],
        json!(["scorer", "bodyparts", "coords"])
    );
    assert_eq!(read["index_name"], Value::Null);
    assert_eq!(read["index_dtype"], "int64");
    assert_eq!(read["dtypes"], json!(["float64"]));
    assert_eq!(read["index"], json!(sample.poses.frames));
    let columns: Vec<Value> = sample
        .poses
        .joint_names
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|c| json!(["bkind3d", n, c])))
        .collect();
    assert_eq!(read["columns"], json!(columns));
    // pandas read NaN where the keypoint is missing, every other value exactly.
    let joints = sample.poses.num_joints();
    let values: Vec<Value> = (0..sample.poses.num_frames())
        .map(|t| {
            json!(sample.poses.positions[t * joints..(t + 1) * joints]
                .iter()
                .flatten()
                .map(|&v| common::number(v))
                .collect::<Vec<_>>())
        })
        .collect();
    assert_same(&json!(values), &read["values"], "values pandas read");
    assert!(float(&read["values"][2][3]).is_nan());
}

#[test]
fn floats_are_written_as_pandas_writes_them() {
    let read = &fixture("dlc3d_checked.json")["read"];
    let reprs = read["float_reprs"].as_array().unwrap();
    assert!(reprs.len() > 70);
    for repr in reprs {
        let repr = repr.as_str().unwrap();
        let value: f64 = repr.parse().unwrap();
        assert_eq!(python_float_repr(value), repr);
    }
}

#[test]
fn missing_values_are_empty_cells_and_names_are_quoted_as_pandas_quotes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.csv");
    let poses = PoseSequence::new(
        vec!["a,b".into(), "say \"hi\"".into()],
        vec![7],
        vec![
            [f64::NAN, f64::INFINITY, -0.0],
            [1e-7, f64::NEG_INFINITY, 2.0],
        ],
    )
    .unwrap();
    write_dlc3d_csv(&path, &poses, "DLC_3D").unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        "scorer,DLC_3D,DLC_3D,DLC_3D,DLC_3D,DLC_3D,DLC_3D\n\
         bodyparts,\"a,b\",\"a,b\",\"a,b\",\"say \"\"hi\"\"\",\"say \"\"hi\"\"\",\"say \"\"hi\"\"\"\n\
         coords,x,y,z,x,y,z\n\
         7,,inf,-0.0,1e-07,-inf,2.0\n"
    );
    // No frames: the three header rows alone.
    let empty = PoseSequence::new(vec!["a".into()], vec![], vec![]).unwrap();
    write_dlc3d_csv(&path, &empty, "s").unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        "scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,y,z\n"
    );
}

#[test]
fn bad_input_is_refused_and_writes_nothing() {
    let sample = common::sample();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.csv");
    std::fs::write(&path, "older").unwrap();
    let check = |poses: &PoseSequence, scorer: &str, needle: &str| {
        let error = write_dlc3d_csv(&path, poses, scorer).unwrap_err();
        assert!(matches!(error, ExportError::Invalid { .. }), "{error:?}");
        let message = error.to_string();
        assert!(
            message.contains("out.csv") && message.contains(needle),
            "{message}"
        );
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "older");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    };
    check(&sample.poses, "", "the scorer name is empty");
    let mut twice = sample.poses.clone();
    twice.joint_names[2] = "nose".into();
    check(&twice, "s", "\"nose\" appears more than once");
    let mut unnamed = sample.poses.clone();
    unnamed.joint_names[1] = String::new();
    check(&unnamed, "s", "joint 1 has an empty name");
    let mut torn = sample.poses.clone();
    torn.positions.pop();
    check(&torn, "s", "14 positions do not fill 5 frames of 3 joints");
    // A folder that does not exist: the write error names the file, nothing is left.
    let missing = dir.path().join("missing").join("out.csv");
    let error = write_dlc3d_csv(&missing, &sample.poses, "s").unwrap_err();
    assert!(matches!(error, ExportError::Write(_)), "{error:?}");
    assert!(error.to_string().contains("out.csv"), "{error}");
    assert_eq!(error.path(), missing);
}
