//! `bkind3d check RUN` run as a user would on a tiny trained run: a clear error before
//! `predict`, then, with the dataset's ground truth deleted (it never reads it), the JSON
//! figures per view, keypoint and pair with the frames cap kept, the readable table, and the
//! report's section of them, `evaluate --run` printing them where there is no ground truth,
//! and both reading the dataset the predictions were made on by default.

mod common;

use common::{fail, s, succeed, synth_sized, train_args};
use serde_json::Value;

#[test]
fn check_reports_the_label_free_figures_of_a_predicted_run_without_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(&synth_sized("synth", "16", "64x64"), root);
    let train: Vec<String> = train_args(&root.join("synth"), &root.join("run"), 3, &[]);
    succeed(&train.iter().map(String::as_str).collect::<Vec<_>>(), root);

    let message = fail(&["check", "run"], root);
    assert!(
        message.contains("predictions") && message.contains("bkind3d predict"),
        "{message}"
    );

    succeed(&["predict", "--run", "run", "--device", "cpu"], root);
    std::fs::remove_dir_all(root.join("synth/ground-truth")).unwrap();

    let json = succeed(&["check", "run", "--frames", "5", "--json"], root);
    let figures: Value = serde_json::from_str(&json).unwrap();
    let sessions = figures["sessions"].as_array().unwrap();
    assert_eq!(sessions.len(), 2, "{json}");
    // 5 frames sampled from each of the 2 sessions, every view.
    assert_eq!(figures["summary"]["sampled_frames"], 10, "{json}");
    let views = figures["views"].as_array().unwrap();
    assert_eq!(views.len(), 2, "{json}");
    for view in views {
        assert_eq!(view["frames"], 10, "{json}");
        for share in ["inside_share", "out_of_view_share"] {
            let value = view[share].as_f64();
            assert!(
                value.is_none_or(|v| (0.0..=1.0).contains(&v)),
                "{share}: {json}"
            );
        }
    }
    let keypoints = figures["keypoints"].as_array().unwrap();
    assert!(!keypoints.is_empty(), "{json}");
    for keypoint in keypoints {
        assert!(keypoint["name"].is_string(), "{json}");
        for part in ["all", "still", "moving"] {
            assert!(keypoint["jitter"].get(part).is_some(), "{json}");
        }
        assert!(keypoint.get("swap_share").is_some(), "{json}");
    }
    let j = keypoints.len();
    assert_eq!(figures["pairs"].as_array().unwrap().len(), j * (j - 1) / 2);
    // 15 steps per session between consecutive frames, all with known keypoints.
    assert_eq!(figures["summary"]["steps"], 30, "{json}");
    assert!(
        figures["summary"]["jitter"]["all"].as_f64().unwrap() > 0.0,
        "{json}"
    );
    assert_eq!(figures["thresholds"]["frames"], 5, "{json}");

    let table = succeed(&["check", "run", "--data", &s(&root.join("synth"))], root);
    assert!(
        table.contains("inside fg") && table.contains("summary: jitter"),
        "{table}"
    );

    let message = fail(&["check", "run", "--frames", "0"], root);
    assert!(message.contains("out of range"), "{message}");

    // The report shows the same figures for the test sessions, without ground truth too.
    succeed(&["report", "--run", "run", "--quality-frames", "5"], root);
    let page = std::fs::read_to_string(root.join("run/report/index.html")).unwrap();
    assert!(page.contains("Quality without labels"), "{page}");
    for chart in ["quality-on-subject.png", "quality-jitter.png"] {
        let png = std::fs::read(root.join("run/report").join(chart)).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{chart}");
    }
    succeed(&["report", "--run", "run", "--quality-frames", "0"], root);
    let page = std::fs::read_to_string(root.join("run/report/index.html")).unwrap();
    assert!(!page.contains("Quality without labels"), "{page}");
    assert!(!root.join("run/report/quality-jitter.png").exists());

    // Without ground truth, evaluate --run gives these figures too, for the test sessions.
    let json = succeed(
        &["evaluate", "--run", "run", "--data", "synth", "--json"],
        root,
    );
    let figures: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(figures["sessions"].as_array().unwrap().len(), 1, "{json}");
    assert_eq!(figures["views"].as_array().unwrap().len(), 2, "{json}");
    assert!(figures["summary"]["steps"].as_u64().unwrap() > 0, "{json}");

    // Predicted again from the dataset's new place, check and report follow the predictions.
    std::fs::rename(root.join("synth"), root.join("moved")).unwrap();
    succeed(
        &[
            "predict", "--run", "run", "--data", "moved", "--device", "cpu",
        ],
        root,
    );
    let json = succeed(&["check", "run", "--frames", "5", "--json"], root);
    assert!(json.contains("\"sessions\""), "{json}");
    succeed(&["report", "--run", "run", "--quality-frames", "5"], root);
    let page = std::fs::read_to_string(root.join("run/report/index.html")).unwrap();
    assert!(
        page.contains("moved") && page.contains("Quality without labels"),
        "{page}"
    );
}
