//! `split.toml`: which sessions train the model and fit the regressor, which choose settings
//! (validation), and which are scored once the settings are chosen (test).

use crate::error::{toml_problem, write_atomically, FormatError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Train, validation and test sessions (different subjects): `train = ["s1", ...]`,
/// `validation = ["s3", ...]`, `test = ["s4", ...]` (a missing list is empty; other keys, such
/// as `[subjects]`, are ignored when reading).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct Split {
    /// Sessions the model trains on and the regressor is fitted on.
    #[serde(default)]
    pub train: Vec<String>,
    /// Sessions scored to choose settings (presets, weights, defaults); never trained on.
    #[serde(default)]
    pub validation: Vec<String>,
    /// Sessions scored once the settings are chosen.
    #[serde(default)]
    pub test: Vec<String>,
}

impl Split {
    /// True when `session` is in the train list.
    pub fn is_train(&self, session: &str) -> bool {
        self.train.iter().any(|s| s == session)
    }

    /// True when `session` is in the validation list.
    pub fn is_validation(&self, session: &str) -> bool {
        self.validation.iter().any(|s| s == session)
    }

    /// True when `session` is in the test list.
    pub fn is_test(&self, session: &str) -> bool {
        self.test.iter().any(|s| s == session)
    }

    /// The three lists with their names, in order.
    pub fn lists(&self) -> [(&'static str, &[String]); 3] {
        [
            ("train", &self.train),
            ("validation", &self.validation),
            ("test", &self.test),
        ]
    }
}

/// Reads `split.toml`: syntax errors give the line and column; an empty or repeated session
/// name, or a session in two lists, is an error.
pub fn read_split(path: &Path) -> Result<Split, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, e))?;
    let split: Split = toml::from_str(&text).map_err(|e| {
        FormatError::invalid(
            path,
            format!(
                "not a split (train = [...], validation = [...], test = [...]): {}",
                toml_problem(&text, &e)
            ),
        )
    })?;
    let lists = split.lists();
    for (list, names) in lists {
        for (i, name) in names.iter().enumerate() {
            if name.trim().is_empty() {
                return Err(FormatError::invalid(
                    path,
                    format!("{list}[{i}] is an empty session name"),
                ));
            }
            if names[..i].contains(name) {
                return Err(FormatError::invalid(
                    path,
                    format!("session {name:?} is listed twice in {list}"),
                ));
            }
        }
    }
    for (a, (first, first_names)) in lists.iter().enumerate() {
        for (second, second_names) in &lists[a + 1..] {
            if let Some(both) = first_names.iter().find(|name| second_names.contains(name)) {
                return Err(FormatError::invalid(
                    path,
                    format!("session {both:?} is in both {first} and {second}"),
                ));
            }
        }
    }
    Ok(split)
}

#[derive(Serialize)]
struct SplitFile<'a> {
    train: &'a [String],
    validation: &'a [String],
    test: &'a [String],
    /// Session -> subject.
    subjects: &'a BTreeMap<String, String>,
}

/// Writes `split.toml` with the subject of every session (atomically).
pub fn write_split(
    path: &Path,
    split: &Split,
    subjects: &BTreeMap<String, String>,
) -> Result<(), FormatError> {
    let text = toml::to_string(&SplitFile {
        train: &split.train,
        validation: &split.validation,
        test: &split.test,
        subjects,
    })
    .map_err(|source| FormatError::TomlEncode {
        path: path.to_path_buf(),
        what: "",
        source,
    })?;
    write_atomically(path, |out| out.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_split_reads_back_with_its_subjects_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("split.toml");
        let split = Split {
            train: vec!["a".into(), "b".into()],
            validation: vec!["d".into()],
            test: vec!["c".into()],
        };
        let subjects = BTreeMap::from([("a".to_string(), "rat1".to_string())]);
        write_split(&path, &split, &subjects).unwrap();
        let back = read_split(&path).unwrap();
        assert_eq!(back, split);
        assert!(back.is_train("b") && back.is_test("c") && !back.is_test("a"));
        assert!(back.is_validation("d") && !back.is_validation("c"));
        std::fs::write(&path, "train = [\"a\"]\ntest = [\"c\"]\n").unwrap();
        assert!(
            read_split(&path).unwrap().validation.is_empty(),
            "a split written before validation existed has none"
        );
    }

    #[test]
    fn a_split_that_is_not_toml_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("split.toml");
        std::fs::write(&path, "train = [").unwrap();
        let error = read_split(&path).unwrap_err().to_string();
        assert!(
            error.contains("split.toml") && error.contains("not a split"),
            "{error}"
        );
    }

    #[test]
    fn repeated_empty_or_shared_sessions_and_syntax_errors_are_reported() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("split.toml");
        for (text, expected) in [
            ("train = [\"a\", \"a\"]\n", "listed twice in train"),
            ("train = [\"a\"]\ntest = [\"\"]\n", "test[0] is an empty"),
            ("train = [\"a\"]\ntest = [\"a\"]\n", "both train and test"),
            (
                "train = [\"a\"]\nvalidation = [\"b\"]\ntest = [\"b\"]\n",
                "both validation and test",
            ),
            (
                "validation = [\"a\", \"a\"]\n",
                "listed twice in validation",
            ),
            ("train = [\"a\"]\ntest = [\"b\"\n", "line 2, column"),
        ] {
            std::fs::write(&path, text).unwrap();
            let error = read_split(&path).unwrap_err().to_string();
            assert!(
                error.contains("split.toml") && error.contains(expected),
                "{text}: {error}"
            );
        }
    }
}
