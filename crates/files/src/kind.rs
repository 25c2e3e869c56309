//! What kind of thing a path is (file, folder, link, FIFO, device), so that an output never
//! replaces a path of another kind.

use std::fmt;
use std::io;
use std::path::Path;

/// The kind of thing found at a path (the path itself: a symbolic link is not followed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// A regular file.
    File,
    /// A folder.
    Folder,
    /// A symbolic link (to anything, or dangling).
    Symlink,
    /// A named pipe.
    Fifo,
    /// A block or character device node.
    Device,
    /// A Unix socket.
    Socket,
}

impl fmt::Display for PathKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PathKind::File => "a regular file",
            PathKind::Folder => "a folder",
            PathKind::Symlink => "a symbolic link",
            PathKind::Fifo => "a named pipe (FIFO)",
            PathKind::Device => "a device node",
            PathKind::Socket => "a socket",
        })
    }
}

/// The kind of `path` itself; `None` when nothing is there.
pub fn path_kind(path: &Path) -> io::Result<Option<PathKind>> {
    use std::os::unix::fs::FileTypeExt;
    let kind = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta.file_type(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    Ok(Some(if kind.is_symlink() {
        PathKind::Symlink
    } else if kind.is_dir() {
        PathKind::Folder
    } else if kind.is_fifo() {
        PathKind::Fifo
    } else if kind.is_block_device() || kind.is_char_device() {
        PathKind::Device
    } else if kind.is_socket() {
        PathKind::Socket
    } else {
        PathKind::File
    }))
}

/// An output file's path that holds something a rewrite would destroy: bkind3d replaces only
/// regular files (the I/O error inside a [`crate::WriteError`]).
#[derive(Debug, thiserror::Error)]
#[error("is {found}, not a regular file: bkind3d replaces only regular files (remove it or choose another path)")]
pub struct NotAFile {
    /// What is there.
    pub found: PathKind,
}

/// `Ok` when `path` is missing or a regular file (what a rename may replace); else the I/O
/// error that says what is there.
pub fn check_replaceable_file(path: &Path) -> io::Result<()> {
    match path_kind(path)? {
        None | Some(PathKind::File) => Ok(()),
        Some(found) => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            NotAFile { found },
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_pipes_and_folders_are_not_replaceable_files() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.csv");
        std::fs::write(&file, "x").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&file, &link).unwrap();
        let fifo = dir.path().join("pipe.csv");
        let name = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo reads only the NUL-terminated name.
        assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0);
        assert!(check_replaceable_file(&file).is_ok());
        assert!(check_replaceable_file(&dir.path().join("new.csv")).is_ok());
        for (path, kind) in [
            (&link, PathKind::Symlink),
            (&fifo, PathKind::Fifo),
            (&dir.path().to_path_buf(), PathKind::Folder),
        ] {
            let error = check_replaceable_file(path).unwrap_err();
            assert!(error.to_string().contains(&kind.to_string()), "{error}");
        }
        assert_eq!(
            path_kind(Path::new("/dev/null")).unwrap(),
            Some(PathKind::Device)
        );
    }
}
