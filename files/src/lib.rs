//! # Umbra files
//!
//! Native file access shared by the front ends that have a file system (the `umbra` command,
//! the native studio, the store's server): reading text within
//! [`Limits::max_file_bytes`](umbra_engine::Limits::max_file_bytes), the BehaviorTree.CPP
//! include loader that resolves `<include path>` relative to the including file, tree files by
//! extension through the engine's one reader and writer per format, and atomic writes.
//!
//! The engine and the other wasm crates never touch the file system; this crate is where that
//! happens, so each of these exists once.

use std::fs::{self, File, OpenOptions};
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;
use umbra_engine::format::btcpp::IncludeLoader;
use umbra_engine::format::{ReadDocument, ReadError, TreeFormat, read_document, write_document};
use umbra_engine::{LimitExceeded, Limits, TreeDocument};

/// Why a file could not be read or written.
#[derive(Debug, Error)]
pub enum FileError {
    /// The operating system refused (missing file, permissions, full disk, …).
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (`cannot read`, `cannot write`, …).
        action: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not UTF-8 text.
    #[error("{}: not UTF-8 text (invalid byte at offset {offset})", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// Where the first invalid byte is.
        offset: usize,
    },
    /// The file (or a document to be written) is over a limit.
    #[error("{}: {source}", path.display())]
    Limit {
        /// The file.
        path: PathBuf,
        /// Which limit.
        #[source]
        source: LimitExceeded,
    },
    /// The extension names no tree format.
    #[error("{}: unknown tree format; expected a `.json` (Umbra) or `.xml` (BehaviorTree.CPP) file", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The tree file does not parse (the message names the file and position).
    #[error(transparent)]
    Tree(#[from] ReadError),
}

impl FileError {
    fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Self::Io { path: path.to_owned(), action, source }
    }
}

/// Reads `path` as UTF-8 text; a file over [`Limits::max_file_bytes`] is refused before it is
/// read (and a file that grows while being read is cut off at the limit and refused too).
pub fn read_text(path: &Path, limits: &Limits) -> Result<String, FileError> {
    let bytes = read_bytes(path, limits)?;
    String::from_utf8(bytes).map_err(|error| FileError::NotUtf8 { path: path.to_owned(), offset: error.utf8_error().valid_up_to() })
}

/// Reads `path` as bytes within [`Limits::max_file_bytes`], like [`read_text`].
pub fn read_bytes(path: &Path, limits: &Limits) -> Result<Vec<u8>, FileError> {
    let file = File::open(path).map_err(|error| FileError::io(path, "cannot read", error))?;
    let size = file.metadata().map_err(|error| FileError::io(path, "cannot read", error))?.len();
    let limit_error = |bytes: u64| FileError::Limit {
        path: path.to_owned(),
        source: LimitExceeded {
            limit: umbra_engine::Limit::FileBytes,
            what: "the file".to_owned(),
            found: bytes,
            maximum: limits.max_file_bytes as u64,
            chain: Vec::new(),
        },
    };
    let maximum = limits.max_file_bytes as u64;
    if size > maximum {
        return Err(limit_error(size));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(maximum.saturating_add(1)).read_to_end(&mut bytes).map_err(|error| FileError::io(path, "cannot read", error))?;
    if bytes.len() as u64 > maximum {
        return Err(limit_error(bytes.len() as u64));
    }
    Ok(bytes)
}

/// The tree format of `path` by its extension.
pub fn tree_format(path: &Path) -> Result<TreeFormat, FileError> {
    path.to_str().and_then(TreeFormat::from_extension).ok_or_else(|| FileError::UnknownFormat { path: path.to_owned() })
}

/// Reads a tree document (format by extension); BT.CPP `<include>`s are read relative to the
/// including file, each within the same limits.
pub fn read_tree(path: &Path, limits: &Limits) -> Result<ReadDocument, FileError> {
    let format = tree_format(path)?;
    let text = read_text(path, limits)?;
    let name = path.display().to_string();
    let mut includes = FileIncludes::new(*limits);
    Ok(read_document(&text, Some(&name), format, &mut includes, limits)?)
}

/// Writes a tree document (format by extension) atomically, refusing a document or file that
/// [`read_tree`] would refuse with the same limits (nothing is written then).
pub fn write_tree(document: &TreeDocument, path: &Path, limits: &Limits) -> Result<(), FileError> {
    let format = tree_format(path)?;
    let text = write_document(document, format, limits).map_err(|source| FileError::Limit { path: path.to_owned(), source })?;
    write_atomically(path, text.as_bytes())
}

/// Reads BT.CPP `<include path="…">` files relative to the including file (the top-level text
/// resolves against the working directory when it has no file name).
#[derive(Clone, Debug)]
pub struct FileIncludes {
    limits: Limits,
}

impl FileIncludes {
    /// A loader reading each included file within `limits`.
    pub fn new(limits: Limits) -> Self {
        Self { limits }
    }
}

impl IncludeLoader for FileIncludes {
    fn load(&mut self, path: &str, from: Option<&str>) -> Result<(String, String), String> {
        let base = from.map(Path::new).and_then(Path::parent).unwrap_or_else(|| Path::new("."));
        let resolved = base.join(path);
        let text = read_text(&resolved, &self.limits).map_err(|error| error.to_string())?;
        Ok((resolved.display().to_string(), text))
    }
}

/// Distinguishes temporary files of concurrent writers in one process.
static TEMPORARY_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` so that `path` holds either its old content or all of the new one,
/// also after a crash or power loss: the bytes go to a new temporary file beside it (a name no
/// other writer uses), are flushed to the disk, the file is renamed over `path`, and the
/// directory entry is flushed too. On failure the temporary file is removed and `path` is
/// untouched.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_owned(),
        _ => PathBuf::from("."),
    };
    let file_name = path.file_name().map(|name| name.to_string_lossy().into_owned()).unwrap_or_default();
    let (temporary, mut file) = create_temporary(&directory, &file_name)?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(|error| FileError::io(&temporary, "cannot write", error))
        .and_then(|()| fs::rename(&temporary, path).map_err(|error| FileError::io(path, "cannot replace", error)));
    drop(file);
    if let Err(error) = written {
        let _ = fs::remove_file(&temporary);
        return Err(error);
    }
    sync_directory(&directory);
    Ok(())
}

fn create_temporary(directory: &Path, file_name: &str) -> Result<(PathBuf, File), FileError> {
    loop {
        let counter = TEMPORARY_COUNTER.fetch_add(1, Ordering::Relaxed);
        let candidate = directory.join(format!(".{file_name}.{}.{counter}.umbra-tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&candidate) {
            Ok(file) => return Ok((candidate, file)),
            Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(error) => return Err(FileError::io(&candidate, "cannot create", error)),
        }
    }
}

/// Flushes a directory's entries (the rename) where the platform allows opening directories.
fn sync_directory(directory: &Path) {
    if let Ok(handle) = File::open(directory) {
        let _ = handle.sync_all();
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn atomic_writes_replace_the_file_and_leave_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tree.json");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "second");
        let names: Vec<String> =
            fs::read_dir(dir.path()).unwrap().map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["tree.json"]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_content() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tree.json");
        write_atomically(&path, b"kept").unwrap();
        // Renaming over a directory fails: the old file stays, the temporary is removed.
        let blocked = dir.path().join("blocked");
        fs::create_dir(&blocked).unwrap();
        fs::write(blocked.join("inside"), b"x").unwrap();
        assert!(write_atomically(&blocked, b"new").is_err());
        assert_eq!(fs::read_to_string(&path).unwrap(), "kept");
        let mut names: Vec<String> =
            fs::read_dir(dir.path()).unwrap().map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        assert_eq!(names, ["blocked", "tree.json"]);
    }

    #[test]
    fn files_over_the_limit_are_refused_unread() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.json");
        fs::write(&path, vec![b' '; 2048]).unwrap();
        let limits = Limits { max_file_bytes: 1024, ..Limits::default() };
        let error = read_text(&path, &limits).unwrap_err();
        assert!(error.to_string().ends_with("the file has 2048 bytes, more than the limit of 1024 (max_file_bytes)"), "{error}");
        fs::write(&path, [0xff, 0xfe]).unwrap();
        assert!(matches!(read_text(&path, &limits), Err(FileError::NotUtf8 { offset: 0, .. })));
    }

    #[test]
    fn includes_resolve_beside_the_including_file_within_the_limits() {
        let dir = tempfile::tempdir().unwrap();
        fs::create_dir(dir.path().join("sub")).unwrap();
        let padding = "x".repeat(200);
        let inner = format!(r#"<root BTCPP_format="4"><!-- {padding} --><BehaviorTree ID="Inner"><AlwaysSuccess/></BehaviorTree></root>"#);
        fs::write(dir.path().join("sub/inner.xml"), inner).unwrap();
        fs::write(
            dir.path().join("main.xml"),
            r#"<root BTCPP_format="4" main_tree_to_execute="Main"><include path="sub/inner.xml"/><BehaviorTree ID="Main"><SubTree ID="Inner"/></BehaviorTree></root>"#,
        )
        .unwrap();
        let read = read_tree(&dir.path().join("main.xml"), &Limits::default()).unwrap();
        assert_eq!(read.document.trees.len(), 2);
        // The top-level file fits, the included one does not.
        let tight = Limits { max_file_bytes: 200, ..Limits::default() };
        let error = read_tree(&dir.path().join("main.xml"), &tight).unwrap_err().to_string();
        assert!(error.contains("inner.xml") && error.contains("max_file_bytes"), "{error}");
    }
}
