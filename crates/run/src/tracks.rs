//! Which subject tracks a run trained on: the SHA-256 of every track file (the localiser's
//! `<session>.csv`, keyed by its path in the tracks folder), recorded in `config.toml`, so that
//! a resume refuses tracks changed since (another `bkind3d locate`), and a prediction says so.

use data::OpenOptions;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// SHA-256 (hex) of each track file, by its path relative to the tracks folder.
pub type TrackDigests = BTreeMap<String, String>;

/// The tracks folder of the dataset at `data` opened with `options`.
pub fn tracks_folder(data: &Path, options: &OpenOptions) -> PathBuf {
    options
        .tracks
        .clone()
        .unwrap_or_else(|| data.join(data::project::TRACKS))
}

/// The digests of the track files (`*.csv`) under `folder`; empty without tracks.
pub fn track_digests(folder: &Path) -> TrackDigests {
    fn walk(root: &Path, dir: &Path, out: &mut TrackDigests) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|e| e == "csv") {
                if let Ok(bytes) = std::fs::read(&path) {
                    let name = path.strip_prefix(root).unwrap_or(&path);
                    out.insert(
                        name.to_string_lossy().into_owned(),
                        format!("{:x}", Sha256::digest(&bytes)),
                    );
                }
            }
        }
    }
    let mut out = TrackDigests::new();
    walk(folder, folder, &mut out);
    out
}

/// What differs between the tracks a run recorded and those there now: one line per track
/// added, removed or changed (empty when they are the same).
pub fn track_changes(recorded: &TrackDigests, now: &TrackDigests) -> Vec<String> {
    let mut changes = Vec::new();
    for (name, digest) in recorded {
        match now.get(name) {
            None => changes.push(format!("{name} is gone")),
            Some(d) if d != digest => changes.push(format!(
                "{name} changed (sha256 {} when the run started, {} now)",
                &digest[..12.min(digest.len())],
                &d[..12.min(d.len())]
            )),
            _ => {}
        }
    }
    for name in now.keys().filter(|n| !recorded.contains_key(*n)) {
        changes.push(format!("{name} is new"));
    }
    changes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_added_or_removed_track_is_named() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("s01.csv"), "a").unwrap();
        std::fs::write(dir.path().join("s02.csv"), "b").unwrap();
        std::fs::write(dir.path().join("s01.png"), "picture").unwrap();
        let before = track_digests(dir.path());
        assert_eq!(before.len(), 2);
        assert!(track_changes(&before, &track_digests(dir.path())).is_empty());
        std::fs::write(dir.path().join("s01.csv"), "moved").unwrap();
        std::fs::remove_file(dir.path().join("s02.csv")).unwrap();
        std::fs::write(dir.path().join("s03.csv"), "c").unwrap();
        let changes = track_changes(&before, &track_digests(dir.path()));
        assert_eq!(changes.len(), 3, "{changes:?}");
        assert!(
            changes[0].starts_with("s01.csv changed (sha256 "),
            "{changes:?}"
        );
        assert_eq!(changes[1..], ["s02.csv is gone", "s03.csv is new"]);
    }
}
