//! The one output rule of bkind3d: a command writes only into a folder it created, an empty
//! one, or one that carries its own marker ([`MARKER`], naming the command that made it and,
//! for a folder replaced whole, every file it wrote). Anything else is refused with a message
//! naming the path and why: a file, link, pipe or device where a folder should be, a folder of
//! other files, another command's output, or one of its own holding files it did not write.

use crate::kind::{path_kind, PathKind};
use crate::WriteError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// File in every output folder bkind3d makes, naming the command and the files it wrote.
pub const MARKER: &str = ".bkind3d-output";

/// Why a command refuses an output folder.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Something other than a folder is at the path.
    #[error("{}: is {found}, not a folder: `bkind3d {command}` writes its output only into a folder it makes (choose another output path)", path.display())]
    NotAFolder {
        /// The output path.
        path: PathBuf,
        /// What is there.
        found: PathKind,
        /// The command refusing it.
        command: String,
    },
    /// A folder with files that no bkind3d command marked as its own.
    #[error("{}: is a folder of other files (it has no {MARKER} marker of `bkind3d {command}`): refusing to write into it (choose a new or empty folder)", path.display())]
    Foreign {
        /// The output path.
        path: PathBuf,
        /// The command refusing it.
        command: String,
    },
    /// The output of another command.
    #[error("{}: is the output of `bkind3d {found}`, not of `bkind3d {command}`: refusing to write into it (choose another output path)", path.display())]
    OtherCommand {
        /// The output path.
        path: PathBuf,
        /// The command that made it.
        found: String,
        /// The command refusing it.
        command: String,
    },
    /// The command's own folder, holding files it did not write (it would replace them).
    #[error("{}: holds {} that `bkind3d {command}` did not write ({}); it replaces the folder whole, so move {} out first or choose another output path", path.display(), count(files.len()), list(files), if files.len() == 1 { "it" } else { "them" })]
    UserFiles {
        /// The output path.
        path: PathBuf,
        /// The command refusing it.
        command: String,
        /// The files found (relative to the folder).
        files: Vec<PathBuf>,
    },
    /// Another process holds the folder's lock.
    #[error(transparent)]
    Busy(#[from] crate::Busy),
    /// What the command would write does not fit on the folder's file system.
    #[error(transparent)]
    NoSpace(#[from] crate::NoSpace),
    /// The folder or its marker could not be read or written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

impl From<crate::LockError> for OutputError {
    fn from(error: crate::LockError) -> OutputError {
        match error {
            crate::LockError::Busy(busy) => OutputError::Busy(busy),
            crate::LockError::Write(error) => OutputError::Write(error),
        }
    }
}

fn count(n: usize) -> String {
    if n == 1 {
        "a file".into()
    } else {
        format!("{n} files")
    }
}

fn list(files: &[PathBuf]) -> String {
    let mut names: Vec<String> = files
        .iter()
        .take(3)
        .map(|f| f.display().to_string())
        .collect();
    if files.len() > 3 {
        names.push(format!("and {} more", files.len() - 3));
    }
    names.join(", ")
}

/// What a marker says: the command that made the folder and the files it wrote there.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Marker {
    /// The command (`predict`, `report`, ...).
    pub command: String,
    /// The files it wrote, relative to the folder (empty for folders never replaced whole).
    pub files: BTreeSet<PathBuf>,
}

impl Marker {
    /// Reads the marker of `folder`; `None` when it has none.
    pub fn read(folder: &Path) -> Result<Option<Marker>, WriteError> {
        let path = folder.join(MARKER);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(WriteError::new(&path, e)),
        };
        let mut command = None;
        let mut files = BTreeSet::new();
        for line in text.lines() {
            if let Some(name) = line.strip_prefix("command = ") {
                command = Some(name.to_string());
            } else if let Some(file) = line.strip_prefix("file = ") {
                files.insert(PathBuf::from(file));
            }
        }
        Ok(command.map(|command| Marker { command, files }))
    }

    /// Writes the marker into `folder` (atomically).
    pub fn write(&self, folder: &Path) -> Result<(), WriteError> {
        let mut text = format!(
            "# Made by `bkind3d {}`: it may replace the files named below (and only those).\n\
             command = {}\n",
            self.command, self.command
        );
        for file in &self.files {
            let name = file.to_string_lossy();
            if name.contains('\n') {
                return Err(WriteError::new(
                    &folder.join(file),
                    std::io::Error::new(
                        std::io::ErrorKind::InvalidInput,
                        "a file name with a line break",
                    ),
                ));
            }
            text.push_str(&format!("file = {name}\n"));
        }
        crate::write_atomic(&folder.join(MARKER), text.as_bytes())
    }

    /// The marker of `folder` listing every file now in it (the marker itself left out).
    pub fn listing(folder: &Path, command: &str) -> Result<Marker, WriteError> {
        Ok(Marker {
            command: command.to_string(),
            files: files_under(folder)?.into_iter().collect(),
        })
    }
}

/// Every file under `folder` (recursively, relative to it), the marker left out.
fn files_under(folder: &Path) -> Result<Vec<PathBuf>, WriteError> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), WriteError> {
        let entries = std::fs::read_dir(dir).map_err(|e| WriteError::new(dir, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| WriteError::new(dir, e))?;
            let path = entry.path();
            let kind = entry.file_type().map_err(|e| WriteError::new(&path, e))?;
            if kind.is_dir() {
                walk(root, &path, out)?;
            } else if dir != root || entry.file_name() != MARKER {
                out.push(path.strip_prefix(root).unwrap_or(&path).to_path_buf());
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(folder, folder, &mut out)?;
    out.sort();
    Ok(out)
}

/// What is at an output folder's path that `command` may write.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Found {
    /// Nothing: the command creates it.
    Nothing,
    /// An empty folder.
    Empty,
    /// A folder the command made before.
    Own(Marker),
}

/// Checks that `command` may replace the folder `path` whole: nothing there, an empty folder,
/// or its own folder holding only files it wrote.
pub fn check_replaceable(path: &Path, command: &str) -> Result<Found, OutputError> {
    let found = check_writable(path, command)?;
    if let Found::Own(marker) = &found {
        let strangers: Vec<PathBuf> = files_under(path)?
            .into_iter()
            .filter(|f| !marker.files.contains(f))
            .collect();
        if !strangers.is_empty() {
            return Err(OutputError::UserFiles {
                path: path.to_path_buf(),
                command: command.to_string(),
                files: strangers,
            });
        }
    }
    Ok(found)
}

/// Refuses `path` when something other than a folder is there (a file, link, pipe or device,
/// which no command writes into or replaces); returns whether a folder is there. Safe to ask
/// before taking the folder's lock, where what a folder holds is not: a racing command may be
/// between making its folder and marking it.
pub fn check_folder_kind(path: &Path, command: &str) -> Result<bool, OutputError> {
    match path_kind(path).map_err(|e| WriteError::new(path, e))? {
        None => Ok(false),
        Some(PathKind::Folder) => Ok(true),
        Some(found) => Err(OutputError::NotAFolder {
            path: path.to_path_buf(),
            found,
            command: command.to_string(),
        }),
    }
}

/// Checks that `command` may write into the folder `path` (adding or rewriting its own files,
/// deleting none): nothing there, an empty folder, or one with its own marker.
pub fn check_writable(path: &Path, command: &str) -> Result<Found, OutputError> {
    if !check_folder_kind(path, command)? {
        return Ok(Found::Nothing);
    }
    let mut entries = std::fs::read_dir(path).map_err(|e| WriteError::new(path, e))?;
    if entries.next().is_none() {
        return Ok(Found::Empty);
    }
    match Marker::read(path)? {
        None => Err(OutputError::Foreign {
            path: path.to_path_buf(),
            command: command.to_string(),
        }),
        Some(marker) if marker.command != command => Err(OutputError::OtherCommand {
            path: path.to_path_buf(),
            found: marker.command,
            command: command.to_string(),
        }),
        Some(marker) => Ok(Found::Own(marker)),
    }
}

/// Makes `path` a folder of `command` to write into (adding files, deleting none): created
/// with its marker when missing, marked when empty, accepted when it carries `command`'s
/// marker, refused otherwise ([`check_writable`]).
pub fn claim_folder(path: &Path, command: &str) -> Result<Found, OutputError> {
    let found = check_writable(path, command)?;
    if !matches!(found, Found::Own(_)) {
        std::fs::create_dir_all(path).map_err(|e| WriteError::new(path, e))?;
        Marker {
            command: command.to_string(),
            files: BTreeSet::new(),
        }
        .write(path)?;
    }
    Ok(found)
}

/// Takes over a folder `command` made before folders carried markers: when `folder` has no
/// marker and every file in it is `command`'s by `is_own` (a path relative to the folder,
/// judged by what the command writes), marks it as `command`'s, listing them; returns whether
/// it did. Any other folder is left as it is (and refused later by the rule).
pub fn adopt_unmarked(
    folder: &Path,
    command: &str,
    is_own: impl Fn(&Path) -> bool,
) -> Result<bool, OutputError> {
    if path_kind(folder).map_err(|e| WriteError::new(folder, e))? != Some(PathKind::Folder)
        || Marker::read(folder)?.is_some()
    {
        return Ok(false);
    }
    let found = files_under(folder)?;
    if found.is_empty() || !found.iter().all(|f| is_own(f)) {
        return Ok(false);
    }
    Marker {
        command: command.to_string(),
        files: found.into_iter().collect(),
    }
    .write(folder)?;
    Ok(true)
}

/// Adds `files` (relative to `folder`) to the marker of `command`'s folder `folder`, so that a
/// later replacement of the folder whole knows them for its own.
pub fn record_files(folder: &Path, command: &str, files: &[PathBuf]) -> Result<(), OutputError> {
    let mut marker = match check_writable(folder, command)? {
        Found::Own(marker) => marker,
        Found::Nothing | Found::Empty => Marker {
            command: command.to_string(),
            files: BTreeSet::new(),
        },
    };
    marker.files.extend(files.iter().cloned());
    std::fs::create_dir_all(folder).map_err(|e| WriteError::new(folder, e))?;
    Ok(marker.write(folder)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_is_replaceable_only_by_the_command_that_made_it_and_only_with_its_files() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("predictions");
        assert_eq!(check_replaceable(&out, "predict").unwrap(), Found::Nothing);
        std::fs::create_dir(&out).unwrap();
        assert_eq!(check_replaceable(&out, "predict").unwrap(), Found::Empty);
        std::fs::write(out.join("s01.csv"), "x").unwrap();
        let foreign = check_replaceable(&out, "predict").unwrap_err();
        assert!(matches!(foreign, OutputError::Foreign { .. }), "{foreign}");
        Marker::listing(&out, "predict")
            .unwrap()
            .write(&out)
            .unwrap();
        assert!(matches!(
            check_replaceable(&out, "predict").unwrap(),
            Found::Own(_)
        ));
        let other = check_replaceable(&out, "report").unwrap_err();
        assert!(other.to_string().contains("`bkind3d predict`"), "{other}");
        std::fs::create_dir(out.join("mine")).unwrap();
        std::fs::write(out.join("mine/notes.txt"), "keep").unwrap();
        let user = check_replaceable(&out, "predict").unwrap_err();
        assert!(user.to_string().contains("mine/notes.txt"), "{user}");
        // Writing into it (deleting nothing) is still allowed.
        assert!(check_writable(&out, "predict").is_ok());
    }

    #[test]
    fn an_unmarked_folder_is_adopted_only_when_every_file_is_the_commands() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("predictions");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("s01.csv"), "x").unwrap();
        std::fs::write(out.join("notes.txt"), "the user's").unwrap();
        let csv = |f: &Path| f.extension().is_some_and(|e| e == "csv");
        assert!(!adopt_unmarked(&out, "predict", csv).unwrap());
        assert!(Marker::read(&out).unwrap().is_none());
        std::fs::remove_file(out.join("notes.txt")).unwrap();
        assert!(adopt_unmarked(&out, "predict", csv).unwrap());
        assert!(matches!(
            check_replaceable(&out, "predict").unwrap(),
            Found::Own(_)
        ));
        assert!(
            !adopt_unmarked(&out, "predict", csv).unwrap(),
            "marked already"
        );
    }

    #[test]
    fn files_and_links_are_never_taken_for_folders() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("notes.txt");
        std::fs::write(&file, "mine").unwrap();
        let link = dir.path().join("link");
        std::os::unix::fs::symlink(dir.path(), &link).unwrap();
        for (path, kind) in [(&file, "a regular file"), (&link, "a symbolic link")] {
            let error = claim_folder(path, "locate").unwrap_err();
            assert!(error.to_string().contains(kind), "{error}");
        }
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    }

    #[test]
    fn a_claimed_folder_carries_its_command() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a/b");
        claim_folder(&out, "locate").unwrap();
        let marker = Marker::read(&out).unwrap().unwrap();
        assert_eq!(marker.command, "locate");
        assert!(matches!(
            claim_folder(&out, "locate").unwrap(),
            Found::Own(_)
        ));
        std::fs::write(out.join("s01.csv"), "track").unwrap();
        assert!(check_replaceable(&out, "locate").is_err());
        record_files(&out, "locate", &["s01.csv".into()]).unwrap();
        assert!(check_replaceable(&out, "locate").is_ok());
    }
}
