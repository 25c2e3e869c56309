//! Finding session files.

use eval::input::{find_session_file, read_prediction, InputError};
use eval::PoseSequence;
use pose::write_pose_csv;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("bkind3d-eval-input-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn folders_and_files_resolve_sessions() {
    let dir = scratch("resolve");
    for file in ["s1.csv", "s1.npz", "s2.csv"] {
        std::fs::write(dir.join(file), "").unwrap();
    }
    let folder = vec![dir.clone()];
    let found = find_session_file(&folder, "s1", &["npz", "csv"], "prediction").unwrap();
    assert_eq!(found, dir.join("s1.npz"));
    let found = find_session_file(&folder, "s2", &["npz", "csv"], "prediction").unwrap();
    assert_eq!(found, dir.join("s2.csv"));
    let file = vec![dir.join("s2.csv")];
    assert_eq!(
        find_session_file(&file, "s2", &["csv"], "ground-truth").unwrap(),
        dir.join("s2.csv")
    );

    let error = find_session_file(&folder, "s7", &["csv"], "ground-truth").unwrap_err();
    assert!(matches!(error, InputError::UnknownSession { .. }));
    let text = error.to_string();
    assert!(
        text.contains("\"s7\"") && text.contains("s7.csv") && text.contains("ground-truth"),
        "{text}"
    );

    let both = vec![dir.clone(), dir.join("s2.csv")];
    let error = find_session_file(&both, "s2", &["csv"], "ground-truth").unwrap_err();
    assert!(matches!(error, InputError::Ambiguous { .. }), "{error}");

    let missing = vec![dir.join("nowhere")];
    let error = find_session_file(&missing, "s2", &["csv"], "ground-truth").unwrap_err();
    assert!(error.to_string().contains("nowhere") && error.to_string().contains("no such file"));
}

#[test]
fn predictions_read_from_csv_and_errors_name_the_file() {
    let dir = scratch("read");
    let poses = PoseSequence::new(vec!["a".into()], vec![0, 1], vec![[1.0; 3], [2.0; 3]]).unwrap();
    write_pose_csv(&dir.join("good.csv"), &poses).unwrap();
    let folder = vec![dir.clone()];
    assert_eq!(read_prediction(&folder, "good").unwrap(), poses);
    std::fs::write(dir.join("bad.npz"), "not a zip").unwrap();
    let error = read_prediction(&folder, "bad").unwrap_err().to_string();
    assert!(error.contains("bad.npz"), "{error}");
}
