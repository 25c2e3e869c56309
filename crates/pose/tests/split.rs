//! Reading `split.toml`: both lists, a missing list, and files that are not splits.

use pose::{read_split, Split};

#[test]
fn splits_read_and_bad_splits_are_reported() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let path = dir.join("split.toml");
    std::fs::write(
        &path,
        "train = [\"a\", \"b\"]\ntest = [\"c\"]\nnote = \"ignored\"\n",
    )
    .unwrap();
    assert_eq!(
        read_split(&path).unwrap(),
        Split {
            train: vec!["a".into(), "b".into()],
            validation: Vec::new(),
            test: vec!["c".into()]
        }
    );
    std::fs::write(&path, "test = [\"c\"]\n").unwrap();
    assert!(read_split(&path).unwrap().train.is_empty());
    std::fs::write(&path, "train = \"a\"\n").unwrap();
    let error = read_split(&path).unwrap_err().to_string();
    assert!(
        error.contains("split.toml") && error.contains("not a split"),
        "{error}"
    );
    let error = read_split(&dir.join("absent.toml"))
        .unwrap_err()
        .to_string();
    assert!(error.contains("absent.toml"), "{error}");
}
