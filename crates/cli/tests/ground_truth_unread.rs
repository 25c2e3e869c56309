//! Ground truth never enters locating, training or predicting: with `ground-truth/` deleted,
//! and with it replaced by other sessions' files (a broken one among them), `locate`, `train`
//! (subject-centred, with the silhouette loss) and `predict` write byte-identical tracks,
//! weights and predictions. Only `evaluate`, `report` and the warnings of `data info` read it.

mod common;
use common::succeed;
use std::path::Path;

/// Copies the files of `from` into `to` (which must not exist), folders included.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Every file below `root` whose path passes `keep`, with its bytes, sorted by path.
fn files(root: &Path, keep: &dyn Fn(&str) -> bool) -> Vec<(String, Vec<u8>)> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.strip_prefix(root).unwrap().display().to_string();
            if path.is_dir() {
                stack.push(path);
            } else if keep(&name) {
                found.push((name, std::fs::read(&path).unwrap()));
            }
        }
    }
    found.sort();
    found
}

/// Locates, trains and predicts on `dataset` (in `dir`), and returns what they wrote that
/// must not depend on the ground truth: the tracks, the final weights and the predictions.
fn outputs(dir: &Path, dataset: &str) -> Vec<(String, Vec<u8>)> {
    let run = dir.join("run");
    if run.exists() {
        std::fs::remove_dir_all(&run).unwrap();
    }
    succeed(&["locate", "--data", dataset], dir);
    succeed(
        &[
            "train",
            "--data",
            dataset,
            "--preset",
            "smoke",
            "--steps",
            "3",
            "--threads",
            "1",
            "--set",
            "model.cube=\"subject\"",
            "--set",
            "loss.w_silhouette=100",
            "--device",
            "cpu",
            "--out",
            "run",
        ],
        dir,
    );
    succeed(
        &[
            "predict",
            "--run",
            "run",
            "--format",
            "anipose,npz",
            "--device",
            "cpu",
        ],
        dir,
    );
    let mut written = files(&dir.join(dataset).join("bkind3d-locate"), &|_| true);
    written.extend(files(&run, &|name| {
        name == "final.safetensors" || name.starts_with("predictions/s")
    }));
    assert!(
        written.len() > 6,
        "{:?}",
        written.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    written
}

#[test]
fn locate_train_and_predict_write_the_same_without_or_with_other_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    succeed(
        &[
            "synth",
            "--sessions",
            "3",
            "--frames",
            "40",
            "--cameras",
            "2",
            "--size",
            "48x48",
            "--output",
            "png",
            "--clean",
            "--out",
            "pristine",
        ],
        dir,
    );
    let scenario = |change: &dyn Fn(&Path)| {
        let dataset = dir.join("ds");
        if dataset.exists() {
            std::fs::remove_dir_all(&dataset).unwrap();
        }
        copy_tree(&dir.join("pristine"), &dataset);
        change(&dataset.join("ground-truth"));
        outputs(dir, "ds")
    };
    let intact = scenario(&|_| {});
    let deleted = scenario(&|truth| std::fs::remove_dir_all(truth).unwrap());
    assert!(
        intact == deleted,
        "deleting the ground truth changed an output"
    );
    let foreign = scenario(&|truth| {
        let read = |s: &str| std::fs::read(truth.join(format!("{s}.csv"))).unwrap();
        let (first, second) = (read("s01-d1"), read("s02-d1"));
        std::fs::write(truth.join("s01-d1.csv"), &second).unwrap();
        std::fs::write(truth.join("s02-d1.csv"), &first).unwrap();
        std::fs::write(truth.join("s03-d1.csv"), "frame,broken\n1,2,3\n").unwrap();
    });
    assert!(
        intact == foreign,
        "other sessions' ground truth changed an output"
    );
}
