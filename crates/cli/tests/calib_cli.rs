//! `bkind3d calib info|project|convert|compare` run as a user would: exit codes, stdout,
//! stderr.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ANIPOSE: &str = r#"
[cam_0]
name = "cam_10"
size = [640, 480]
matrix = [[500.0, 0.0, 319.5], [0.0, 505.0, 239.5], [0.0, 0.0, 1.0]]
distortions = [-0.1, 0.01, 0.0, 0.0, 0.0]
rotation = [0.0, 0.0, 0.0]
translation = [0.0, 0.0, 1000.0]

[cam_1]
name = "cam_2"
size = [1280, 1024]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 512.0], [0.0, 0.0, 1.0]]
distortions = [0.02, -0.01, 0.001, 0.0]
rotation = [0.0, 3.141592653589793, 0.0]
translation = [0.0, 0.0, 1000.0]
fisheye = true

[metadata]
"#;

fn bkind3d(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bkind3d"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn geometry_fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../geometry/tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path: PathBuf = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn stdout_json(output: &Output) -> serde_json::Value {
    assert!(
        output.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("stdout is JSON")
}

fn failure(output: &Output) -> String {
    assert!(!output.status.success(), "expected failure");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn info_lists_cameras_in_natural_order_with_centres() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "calibration.toml", ANIPOSE);
    let report = stdout_json(&bkind3d(&["calib", "info", &file, "--json"]));
    assert_eq!(report["format"], "anipose");
    assert_eq!(report["unit"], serde_json::Value::Null);
    let cameras = report["cameras"].as_array().unwrap();
    assert_eq!(cameras[0]["name"], "cam_2");
    assert_eq!(cameras[1]["name"], "cam_10");
    assert_eq!(cameras[0]["model"], "fisheye");
    assert_eq!(cameras[1]["fy"], 505.0);
    assert_eq!(cameras[1]["size"], serde_json::json!([640, 480]));
    // cam_10: R = I, t = (0, 0, 1000) -> centre (0, 0, -1000); cam_2 rotated by pi about y -> (0, 0, 1000).
    let z = |i: usize| cameras[i]["centre"][2].as_f64().unwrap();
    assert!((z(1) + 1000.0).abs() < 1e-9 && (z(0) - 1000.0).abs() < 1e-9);
    assert!((report["centre_spread"].as_f64().unwrap() - 2000.0).abs() < 1e-9);
    let text = bkind3d(&["calib", "info", &file]);
    assert!(text.status.success());
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(
        text.contains("2 cameras") && text.contains("cam_10  640x480  fx 500.000"),
        "{text}"
    );
}

#[test]
fn project_prints_pixels_and_null_behind_the_camera() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "calibration.toml", ANIPOSE);
    let points = write(dir.path(), "points.csv", "id,x,y,z\n0,0,0,0\n1,0,0,-2000\n");
    let report = stdout_json(&bkind3d(&[
        "calib", "project", &file, "--points", &points, "--json",
    ]));
    let rows = report["points"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // The origin is on both optical axes: it projects to each principal point.
    let origin = rows[0]["pixels"].as_array().unwrap();
    assert_eq!(origin[0]["camera"], "cam_2");
    assert!((origin[0]["u"].as_f64().unwrap() - 640.0).abs() < 1e-9);
    assert!((origin[1]["v"].as_f64().unwrap() - 239.5).abs() < 1e-9);
    // (0, 0, -2000) is in front of cam_2 (at z = 1000, looking down -z) and behind cam_10.
    let far = rows[1]["pixels"].as_array().unwrap();
    assert!(far[0]["u"].is_number());
    assert_eq!(far[1]["u"], serde_json::Value::Null);
    assert_eq!(far[1]["in_image"], false);
    let csv = bkind3d(&["calib", "project", &file, "--points", &points]);
    let csv = String::from_utf8(csv.stdout).unwrap();
    assert!(
        csv.starts_with("point,camera,u,v,in_image\n0,cam_2,640.000000,512.000000,true"),
        "{csv}"
    );
    assert!(csv.contains("1,cam_10,null,null,false"), "{csv}");
}

#[test]
fn convert_writes_an_anipose_file_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir
        .path()
        .join("rat7m_calibration.toml")
        .display()
        .to_string();
    let mat = geometry_fixture("rat7m_like_compressed.mat");
    let run = bkind3d(&["calib", "convert", &mat, &out, "--size", "1328x1048"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let original = stdout_json(&bkind3d(&[
        "calib",
        "info",
        &mat,
        "--size",
        "1328x1048",
        "--json",
    ]));
    let converted = stdout_json(&bkind3d(&["calib", "info", &out, "--json"]));
    assert_eq!(original["format"], "Rat7M");
    assert_eq!(converted["format"], "anipose");
    let (a, b) = (
        original["cameras"].as_array().unwrap(),
        converted["cameras"].as_array().unwrap(),
    );
    assert_eq!(a.len(), 3);
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x["name"], y["name"]);
        assert_eq!(x["fx"], y["fx"]);
        assert_eq!(x["distortion"], y["distortion"]);
        for i in 0..3 {
            let (p, q) = (
                x["centre"][i].as_f64().unwrap(),
                y["centre"][i].as_f64().unwrap(),
            );
            assert!((p - q).abs() < 1e-9 * p.abs().max(1.0));
        }
    }
}

#[test]
fn compare_measures_a_moved_principal_point_and_a_shifted_camera_and_refuses_no_common_camera() {
    let dir = tempfile::tempdir().unwrap();
    let first = write(dir.path(), "first.toml", ANIPOSE);
    // cam_10's centre moves from (0, 0, -1000) to (0, 0, -1030); cam_2's principal point by
    // (3, -4) px.
    let moved = ANIPOSE
        .replacen(
            "translation = [0.0, 0.0, 1000.0]",
            "translation = [0.0, 0.0, 1030.0]",
            1,
        )
        .replace("[0.0, 800.0, 512.0]", "[0.0, 800.0, 508.0]")
        .replace("[[800.0, 0.0, 640.0]", "[[800.0, 0.0, 643.0]");
    let second = write(dir.path(), "second.toml", &moved);
    let report = stdout_json(&bkind3d(&["calib", "compare", &first, &second, "--json"]));
    let cameras = report["cameras"].as_array().unwrap();
    let of = |name: &str, field: &str| {
        cameras.iter().find(|c| c["name"] == name).unwrap()[field]
            .as_f64()
            .unwrap()
    };
    assert!((of("cam_10", "centre_distance") - 30.0).abs() < 1e-9);
    assert_eq!(of("cam_10", "rotation_deg"), 0.0);
    assert!((of("cam_2", "principal_point_px") - 5.0).abs() < 1e-9);
    assert_eq!(of("cam_2", "centre_distance"), 0.0);
    let table = bkind3d(&["calib", "compare", &first, &second]);
    assert!(table.status.success());
    assert!(String::from_utf8_lossy(&table.stdout).contains("cam_10"));
    let renamed = write(
        dir.path(),
        "renamed.toml",
        &ANIPOSE.replace("cam_", "other_"),
    );
    let none = failure(&bkind3d(&["calib", "compare", &first, &renamed]));
    assert!(none.contains("no camera in common"), "{none}");
    let few = failure(&bkind3d(&["calib", "compare", &first, &second, "--align"]));
    assert!(few.contains("at least 3 common cameras"), "{few}");
}

#[test]
fn bad_files_fail_with_the_file_and_field_in_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let bad_k = write(
        dir.path(),
        "bad_k.toml",
        &ANIPOSE.replacen("[0.0, 0.0, 1.0]]", "[319.5, 239.5, 1.0]]", 1),
    );
    let stderr = failure(&bkind3d(&["calib", "info", &bad_k]));
    assert!(
        stderr.contains("bad_k.toml")
            && stderr.contains("[cam_0] matrix")
            && stderr.contains("last row"),
        "{stderr}"
    );
    let empty = write(dir.path(), "empty.toml", "");
    let stderr = failure(&bkind3d(&["calib", "info", &empty]));
    assert!(stderr.contains("empty.toml: the file is empty"), "{stderr}");
    let missing = write(
        dir.path(),
        "missing.toml",
        &ANIPOSE.replacen("translation = [0.0, 0.0, 1000.0]\n", "", 1),
    );
    let stderr = failure(&bkind3d(&[
        "calib",
        "convert",
        &missing,
        &dir.path().join("o.toml").display().to_string(),
    ]));
    assert!(
        stderr.contains("[cam_0] translation: missing key"),
        "{stderr}"
    );
    assert!(!dir.path().join("o.toml").exists());
    let stderr = failure(&bkind3d(&[
        "calib",
        "info",
        &geometry_fixture("dannce_like.mat"),
    ]));
    assert!(stderr.contains("--size"), "{stderr}");
    let bytes = std::fs::read(geometry_fixture("dannce_like.mat")).unwrap();
    let cut = dir.path().join("cut.mat");
    std::fs::write(&cut, &bytes[..700]).unwrap();
    let stderr = failure(&bkind3d(&[
        "calib",
        "info",
        &cut.display().to_string(),
        "--size",
        "640x480",
    ]));
    assert!(
        stderr.contains("cut.mat") && stderr.contains("truncated"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
}

#[test]
fn bad_points_and_arguments_fail_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "calibration.toml", ANIPOSE);
    let points = write(dir.path(), "points.csv", "x,y\n1,2\n");
    let stderr = failure(&bkind3d(&["calib", "project", &file, "--points", &points]));
    assert!(
        stderr.contains("points.csv") && stderr.contains("no column \"z\""),
        "{stderr}"
    );
    let points = write(dir.path(), "nan.csv", "x,y,z\n1,2,3\n1,nan,3\n");
    let stderr = failure(&bkind3d(&["calib", "project", &file, "--points", &points]));
    assert!(stderr.contains("nan.csv: line 3"), "{stderr}");
    let stderr = failure(&bkind3d(&["calib", "info", &file, "--size", "640by480"]));
    assert!(stderr.contains("WIDTHxHEIGHT"), "{stderr}");
}
