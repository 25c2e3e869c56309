//! Every results table committed under `docs/results/` is the one its committed
//! `results.jsonl` makes (`bkind3d experiment table`), so that no figure in it is typed by
//! hand; and every experiment named there has its experiment file in `experiments/`.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn each_committed_table_is_made_from_its_committed_rows() {
    let mut folders: Vec<PathBuf> = std::fs::read_dir(root().join("docs/results"))
        .expect("docs/results exists")
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.join("results.jsonl").is_file())
        .collect();
    folders.sort();
    assert!(!folders.is_empty(), "no results.jsonl under docs/results");
    for folder in folders {
        let rows = experiment::read_rows(&folder.join("results.jsonl")).unwrap();
        let table = std::fs::read_to_string(folder.join("results.md")).unwrap();
        assert!(
            table == experiment::markdown(&rows),
            "{}/results.md is not what its results.jsonl makes: remake it with `bkind3d \
             experiment table {}/results.jsonl`",
            folder.display(),
            folder.display()
        );
        for row in &rows {
            let file = root().join(format!("experiments/{}.toml", row.experiment));
            assert!(file.is_file(), "{} has no experiment file", row.experiment);
        }
    }
}
