//! What the NWB files record beyond the keypoints, that only the user knows: the people, the
//! experiment, each subject's species, sex and age, each session's start. Read from
//! `metadata.toml` in the dataset's folder ([`Metadata::read`]), overridden by `predict`'s
//! options ([`SubjectDetails`] in [`Metadata::with_overrides`]).
//!
//! ```toml
//! experimenter = ["Doe, Jane"]
//! experiment_description = "Mice exploring an open field"
//! keywords = ["open field"]
//! institution = "Example Institute"
//! lab = "Behaviour Lab"
//!
//! [subject]                 # every subject, unless [subjects.<id>] says otherwise
//! species = "Mus musculus"
//! sex = "F"                 # M, F, U (unknown) or O (other)
//! age = "P90D"              # ISO 8601 duration since birth
//!
//! [subjects.mouse-7]        # a subject id of split.toml's [subjects]
//! age = "P120D"
//!
//! [sessions.s01-d1]
//! start_time = "2024-03-01T09:30:00+01:00"   # RFC 3339 with a UTC offset
//!
//! [sessions."S9/Walking-1"]  # a name with `/` in quotes
//! start_time = "2024-03-02T10:00:00Z"
//! ```

use crate::PredictionsError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// File name of the metadata in a dataset's folder.
pub const METADATA: &str = "metadata.toml";

/// A subject's details; each unset one falls back to the next source.
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectDetails {
    /// Latin binomial (`Mus musculus`) or an NCBI taxonomy URL.
    pub species: Option<String>,
    /// `M`, `F`, `U` (unknown) or `O` (other).
    pub sex: Option<String>,
    /// ISO 8601 duration since birth (`P90D`, `P12W`, a range `P90D/P120D`).
    pub age: Option<String>,
    /// Free text (strain, provenance).
    pub description: Option<String>,
}

impl SubjectDetails {
    /// These details, each unset one taken from `fallback`.
    pub fn or(&self, fallback: &SubjectDetails) -> SubjectDetails {
        let pick = |a: &Option<String>, b: &Option<String>| a.clone().or_else(|| b.clone());
        SubjectDetails {
            species: pick(&self.species, &fallback.species),
            sex: pick(&self.sex, &fallback.sex),
            age: pick(&self.age, &fallback.age),
            description: pick(&self.description, &fallback.description),
        }
    }

    /// Checks the sex and the age; `origin` names where they came from in the error.
    pub fn check(&self, origin: &str) -> Result<(), PredictionsError> {
        if let Some(sex) = &self.sex {
            if !["M", "F", "U", "O"].contains(&sex.as_str()) {
                return Err(PredictionsError::MetadataValue {
                    origin: origin.into(),
                    field: "sex",
                    value: sex.clone(),
                    expected: "M, F, U (unknown) or O (other)",
                });
            }
        }
        if let Some(age) = &self.age {
            if !is_iso_duration(age) {
                return Err(PredictionsError::MetadataValue {
                    origin: origin.into(),
                    field: "age",
                    value: age.clone(),
                    expected: "an ISO 8601 duration since birth such as P90D, P12W or \
                               P90D/P120D",
                });
            }
        }
        Ok(())
    }
}

/// One session's entry.
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionDetails {
    /// When the recording started (RFC 3339 with a UTC offset).
    pub start_time: Option<String>,
}

/// The metadata of a dataset's NWB files.
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metadata {
    /// Who recorded (`Last, First`).
    #[serde(default)]
    pub experimenter: Vec<String>,
    /// What the experiment was.
    pub experiment_description: Option<String>,
    /// Keywords of the experiment.
    #[serde(default)]
    pub keywords: Vec<String>,
    /// Where it was recorded.
    pub institution: Option<String>,
    /// The lab.
    pub lab: Option<String>,
    /// Details of every subject.
    #[serde(default)]
    pub subject: SubjectDetails,
    /// Details of single subjects, by subject id (over [`Metadata::subject`]).
    #[serde(default)]
    pub subjects: BTreeMap<String, SubjectDetails>,
    /// Details of sessions, by session name.
    #[serde(default)]
    pub sessions: BTreeMap<String, SessionDetails>,
}

impl Metadata {
    /// `metadata.toml` of the dataset folder `root` (empty when there is none). Errors: a
    /// file that is not this TOML, a sex or age of the wrong form, a start time that is not
    /// RFC 3339 with an offset, a session not among `sessions` (a typo would silently leave
    /// its start unknown).
    pub fn read(root: &Path, sessions: &[&str]) -> Result<Metadata, PredictionsError> {
        let path = root.join(METADATA);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Metadata::default()),
            Err(source) => return Err(PredictionsError::Io { path, source }),
        };
        let metadata: Metadata =
            toml::from_str(&text).map_err(|source| PredictionsError::Metadata {
                path: path.clone(),
                source,
            })?;
        metadata.check(&path, sessions)?;
        Ok(metadata)
    }

    fn check(&self, path: &Path, sessions: &[&str]) -> Result<(), PredictionsError> {
        let origin = path.display().to_string();
        self.subject.check(&origin)?;
        for (id, details) in &self.subjects {
            details.check(&format!("{origin} [subjects.{id}]"))?;
        }
        for (session, details) in &self.sessions {
            if !sessions.contains(&session.as_str()) {
                return Err(PredictionsError::MetadataSession {
                    path: path.to_path_buf(),
                    session: session.clone(),
                });
            }
            if let Some(start) = &details.start_time {
                if export::normalize_rfc3339(start).is_none() {
                    return Err(PredictionsError::MetadataValue {
                        origin: format!("{origin} [sessions.{session}]"),
                        field: "start_time",
                        value: start.clone(),
                        expected: "an RFC 3339 date-time with a UTC offset such as \
                                   2024-03-01T09:30:00+01:00",
                    });
                }
            }
        }
        Ok(())
    }

    /// This metadata with `subject` (`predict`'s options) over every subject's details and
    /// `experimenter` (when not empty) in place of the file's.
    pub fn with_overrides(mut self, subject: &SubjectDetails, experimenter: &[String]) -> Self {
        self.subject = subject.or(&self.subject);
        for details in self.subjects.values_mut() {
            *details = subject.or(details);
        }
        if !experimenter.is_empty() {
            self.experimenter = experimenter.to_vec();
        }
        self
    }

    /// The details of subject `id`: its own entry over the common one.
    pub fn subject_details(&self, id: &str) -> SubjectDetails {
        match self.subjects.get(id) {
            Some(own) => own.or(&self.subject),
            None => self.subject.clone(),
        }
    }

    /// The start of session `session`, when given.
    pub fn start_time(&self, session: &str) -> Option<&str> {
        self.sessions.get(session)?.start_time.as_deref()
    }
}

/// An ISO 8601 duration (`P90D`, `P1Y2M`, `PT12H`, `P12W`), or a range of two (`P90D/P120D`),
/// as nwbinspector's age check takes them.
fn is_iso_duration(text: &str) -> bool {
    text.split('/').count() <= 2
        && text.split('/').all(|part| {
            let Some(rest) = part.strip_prefix('P') else {
                return false;
            };
            let (date, time) = rest.split_once('T').unwrap_or((rest, ""));
            let fields = |s: &str, units: &str| {
                let mut digits = 0;
                for c in s.chars() {
                    if c.is_ascii_digit() || c == '.' {
                        digits += 1;
                    } else if units.contains(c) && digits > 0 {
                        digits = 0;
                    } else {
                        return false;
                    }
                }
                digits == 0
            };
            !rest.is_empty()
                && rest != "T"
                && fields(date, "YMWD")
                && fields(time, "HMS")
                && !(rest.contains('T') && time.is_empty())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_are_iso_8601() {
        for good in [
            "P90D",
            "P1Y2M",
            "PT12H",
            "P12W",
            "P1DT2H",
            "P90D/P120D",
            "P0.5D",
        ] {
            assert!(is_iso_duration(good), "{good}");
        }
        for bad in [
            "",
            "90 days",
            "P",
            "PT",
            "P1DT",
            "D90",
            "P90",
            "P90D/P1/P2",
            "PXD",
        ] {
            assert!(!is_iso_duration(bad), "{bad}");
        }
    }

    #[test]
    fn a_file_is_read_checked_and_overridden() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            Metadata::read(dir.path(), &["s01"]).unwrap(),
            Metadata::default()
        );
        let text = "experimenter = [\"Doe, Jane\"]\n[subject]\nspecies = \"Mus musculus\"\n\
                    sex = \"F\"\n[subjects.m7]\nage = \"P120D\"\n\
                    [sessions.s01]\nstart_time = \"2024-03-01T09:30:00+01:00\"\n";
        std::fs::write(dir.path().join(METADATA), text).unwrap();
        let metadata = Metadata::read(dir.path(), &["s01", "s02"]).unwrap();
        assert_eq!(
            metadata.start_time("s01"),
            Some("2024-03-01T09:30:00+01:00")
        );
        assert_eq!(metadata.start_time("s02"), None);
        let m7 = metadata.subject_details("m7");
        assert_eq!(
            (m7.species.as_deref(), m7.sex.as_deref(), m7.age.as_deref()),
            (Some("Mus musculus"), Some("F"), Some("P120D"))
        );
        assert_eq!(metadata.subject_details("m8").age, None);
        let options = SubjectDetails {
            sex: Some("M".into()),
            ..SubjectDetails::default()
        };
        let overridden = metadata.with_overrides(&options, &["Roe, Richard".into()]);
        assert_eq!(overridden.subject_details("m7").sex.as_deref(), Some("M"));
        assert_eq!(overridden.subject_details("m8").sex.as_deref(), Some("M"));
        assert_eq!(overridden.experimenter, ["Roe, Richard"]);

        for (text, needle) in [
            ("[sessions.s03]\n", "s03"),
            ("[subject]\nsex = \"female\"\n", "sex \"female\""),
            (
                "[subjects.m1]\nage = \"90 days\"\n",
                "[subjects.m1]: age \"90 days\"",
            ),
            (
                "[sessions.s01]\nstart_time = \"2024-03-01 09:30\"\n",
                "start_time \"2024-03-01 09:30\"",
            ),
            ("species = \"Mus musculus\"\n", "unknown field"),
        ] {
            std::fs::write(dir.path().join(METADATA), text).unwrap();
            let error = Metadata::read(dir.path(), &["s01"])
                .unwrap_err()
                .to_string();
            assert!(
                error.contains("metadata.toml") && error.contains(needle),
                "{needle:?} not in {error}"
            );
        }
    }
}
