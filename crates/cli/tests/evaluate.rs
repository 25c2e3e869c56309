//! `bkind3d evaluate` run as a user would, on small files written here: a known answer through
//! `--json`, the readable table, and clear errors for bad input.

use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Two zero-centroid 4-joint poses (extent 4 each) the ground truth alternates between.
const POSE_A: [[f64; 3]; 4] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 2.0, 0.0],
    [0.0, -2.0, 0.0],
];
const POSE_B: [[f64; 3]; 4] = [
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
    [2.0, 0.0, 0.0],
    [-2.0, 0.0, 0.0],
];

fn bkind3d(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bkind3d"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bkind3d-evaluate-{}-{name}", std::process::id()));
    std::fs::create_dir_all(dir.join("gt")).unwrap();
    std::fs::create_dir_all(dir.join("pred")).unwrap();
    dir
}

/// Ground-truth poses of frames `first..first + n` at a moving centroid, `[n][4]`.
fn truth(first: usize, n: usize) -> Vec<(usize, [[f64; 3]; 4])> {
    (0..n)
        .map(|t| {
            let template = if t % 2 == 0 { POSE_A } else { POSE_B };
            let c = [t as f64 * 3.0, (t * t % 7) as f64, 100.0 - t as f64];
            (
                first + t,
                template.map(|p| [p[0] + c[0], p[1] + c[1], p[2] + c[2]]),
            )
        })
        .collect()
}

/// Two keypoints, a bias-free linear image of the truth.
fn predicted(g: &[[f64; 3]; 4]) -> [[f64; 3]; 2] {
    [
        [
            2.0 * g[0][1] + g[3][0],
            -g[1][0] + g[2][2],
            0.5 * g[3][2] + g[0][0],
        ],
        [
            g[0][2] + g[1][1],
            g[2][0] - g[3][1] + g[2][1],
            3.0 * g[1][2],
        ],
    ]
}

fn write_truth(dir: &Path, session: &str, frames: &[(usize, [[f64; 3]; 4])]) {
    let mut text = String::from("frame");
    for joint in ["nose", "tail", "left", "right"] {
        write!(text, ",{joint}_x,{joint}_y,{joint}_z").unwrap();
    }
    for (frame, pose) in frames {
        write!(text, "\n{frame}").unwrap();
        for p in pose {
            write!(text, ",{},{},{}", p[0], p[1], p[2]).unwrap();
        }
    }
    std::fs::write(dir.join("gt").join(format!("{session}.csv")), text + "\n").unwrap();
}

/// An anipose pose-3d CSV (with `M_ij`, `center_i` and `fnum` columns).
fn write_pose3d(dir: &Path, session: &str, frames: &[(usize, [[f64; 3]; 4])]) {
    let mut text = String::new();
    for kp in ["kp00", "kp01"] {
        write!(
            text,
            "{kp}_x,{kp}_y,{kp}_z,{kp}_error,{kp}_ncams,{kp}_score,"
        )
        .unwrap();
    }
    text.push_str("M_00,M_01,M_02,M_10,M_11,M_12,M_20,M_21,M_22,center_0,center_1,center_2,fnum");
    for (frame, pose) in frames {
        text.push('\n');
        for p in predicted(pose) {
            write!(text, "{},{},{},0.5,3,0.9,", p[0], p[1], p[2]).unwrap();
        }
        write!(text, "1,0,0,0,1,0,0,0,1,0,0,0,{frame}").unwrap();
    }
    std::fs::write(dir.join("pred").join(format!("{session}.csv")), text + "\n").unwrap();
}

/// The same predictions as `predict` writes them: a keypoint `.npz`.
fn write_npz(dir: &Path, session: &str, frames: &[(usize, [[f64; 3]; 4])]) {
    let positions = frames
        .iter()
        .flat_map(|(_, pose)| predicted(pose))
        .collect();
    let keypoints = eval::PoseSequence::new(
        eval::PoseSequence::keypoint_names(2),
        frames.iter().map(|(f, _)| *f).collect(),
        positions,
    )
    .unwrap();
    let archive = pose::KeypointArchive {
        keypoints,
        edges: vec![[0, 1]],
        edge_weights: vec![1.0],
        cameras: vec![],
    };
    let path = dir.join("pred").join(format!("{session}.npz"));
    pose::write_keypoint_archive(&path, &archive).unwrap();
}

/// s1, s2 train (CSV and npz predictions), s3 test (CSV).
fn dataset(name: &str) -> PathBuf {
    let dir = scratch(name);
    for (session, first, n) in [("s1", 0, 40), ("s2", 100, 30), ("s3", 7, 20)] {
        let frames = truth(first, n);
        write_truth(&dir, session, &frames);
        if session == "s2" {
            write_npz(&dir, session, &frames);
        } else {
            write_pose3d(&dir, session, &frames);
        }
    }
    std::fs::write(
        dir.join("split.toml"),
        "train = [\"s1\", \"s2\"]\ntest = [\"s3\"]\n",
    )
    .unwrap();
    dir
}

fn run(dir: &Path, extra: &[&str]) -> Output {
    let (pred, gt, split) = (dir.join("pred"), dir.join("gt"), dir.join("split.toml"));
    let mut args = vec![
        "evaluate",
        "--pred",
        pred.to_str().unwrap(),
        "--gt",
        gt.to_str().unwrap(),
    ];
    args.extend(["--split", split.to_str().unwrap()]);
    args.extend(extra);
    bkind3d(&args)
}

fn row<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .unwrap()
}

#[test]
fn json_report_has_the_known_answer() {
    let dir = dataset("json");
    let out = run(&dir, &["--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    // The predictions are a linear image of the truth: the bias-free regressor recovers it.
    assert!(
        row(&report, "model")["errors"]["mean"]["mpjpe"]
            .as_f64()
            .unwrap()
            < 1e-8
    );
    assert!(
        row(&report, "truth -> truth")["errors"]["mean"]["pmpjpe"]
            .as_f64()
            .unwrap()
            < 1e-8
    );
    // The mean train pose (A + B) / 2 is off by |A - B| / 2: 3 sqrt(2) / 4 on average.
    let centroid = row(&report, "centroid baseline");
    let mpjpe = centroid["errors"]["mean"]["mpjpe"].as_f64().unwrap();
    assert!(
        (mpjpe - 0.75 * std::f64::consts::SQRT_2).abs() < 1e-12,
        "{mpjpe}"
    );
    let percent = centroid["percent_of_body_length"]["mpjpe"]
        .as_f64()
        .unwrap();
    assert!(
        (percent - 25.0 * mpjpe).abs() < 1e-9,
        "body length 4: {percent}"
    );
    assert_eq!(report["body_length"]["value"], 4.0);
    assert_eq!(report["test"]["used_frames"], 20);
    assert_eq!(report["train"]["used_frames"], 70);
    assert_eq!(report["prediction_joints"], 2);
    let per_joint = centroid["errors"]["per_joint"].as_array().unwrap();
    assert_eq!(per_joint.len(), 4);
    assert!(
        (per_joint[2]["mean_shift_mpjpe"].as_f64().unwrap() - std::f64::consts::SQRT_2).abs()
            < 1e-12
    );
}

#[test]
fn the_table_names_rows_columns_and_the_body_length() {
    let dir = dataset("table");
    let out = run(
        &dir,
        &[
            "--regressor",
            "ridge",
            "--alpha",
            "0.5",
            "--body-length",
            "2",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for expected in [
        "ridge (alpha 0.5",
        "centroid baseline",
        "truth -> truth",
        "PMPJPE",
        "N-MPJPE",
        "right",
        "body length: 2.000",
    ] {
        assert!(text.contains(expected), "{expected:?} missing from\n{text}");
    }
}

fn fails_with(out: &Output, expected: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "should fail; stdout {}",
        String::from_utf8_lossy(&out.stdout)
    );
    for e in expected {
        assert!(stderr.contains(e), "{e:?} missing from stderr: {stderr}");
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    // A prediction with fewer frames than the ground truth.
    let dir = dataset("short");
    write_pose3d(&dir, "s3", &truth(7, 12));
    fails_with(&run(&dir, &[]), &["\"s3\"", "no frame 19"]);

    // A split naming an unknown session.
    let dir = dataset("unknown");
    std::fs::write(
        dir.join("split.toml"),
        "train = [\"s1\", \"s9\"]\ntest = [\"s3\"]\n",
    )
    .unwrap();
    fails_with(
        &run(&dir, &[]),
        &["\"s9\"", "no ground-truth file", "s9.csv"],
    );

    // An empty train split.
    std::fs::write(dir.join("split.toml"), "train = []\ntest = [\"s3\"]\n").unwrap();
    fails_with(&run(&dir, &[]), &["train split is empty"]);

    // All-NaN ground truth in the test split.
    let dir = dataset("nan");
    let nan: Vec<_> = truth(7, 20)
        .into_iter()
        .map(|(f, _)| (f, [[f64::NAN; 3]; 4]))
        .collect();
    write_truth(&dir, "s3", &nan);
    fails_with(
        &run(&dir, &[]),
        &[
            "test split has no usable frame",
            "20 have a missing (NaN) joint",
        ],
    );

    // Predictions for other sessions only (a different session set).
    let dir = dataset("sessions");
    std::fs::remove_file(dir.join("pred/s3.csv")).unwrap();
    fails_with(&run(&dir, &[]), &["\"s3\"", "no prediction file"]);
}
