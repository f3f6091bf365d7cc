//! Content-addressed blobs in a directory (`sha256/ab/cdef…`): written to a unique temporary
//! file, fsynced, renamed into place and the directory fsynced, so a blob the index refers to
//! is always whole. Replicas share the directory (a network file system); the same digest
//! always holds the same bytes, so concurrent writers cannot disagree.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use umbra_store::{digest_of, is_digest};

/// The blob directory.
#[derive(Clone, Debug)]
pub struct BlobStore {
    root: PathBuf,
}

impl BlobStore {
    /// Opens (creating) the blob directory at `root`.
    pub fn open(root: &Path) -> std::io::Result<Self> {
        std::fs::create_dir_all(root.join("sha256"))?;
        std::fs::create_dir_all(root.join("tmp"))?;
        Ok(Self { root: root.to_owned() })
    }

    fn path_of(&self, digest: &str) -> Option<PathBuf> {
        if !is_digest(digest) {
            return None;
        }
        let hex = &digest["sha256:".len()..];
        Some(self.root.join("sha256").join(&hex[..2]).join(hex))
    }

    /// Stores `bytes` durably; returns their digest.
    pub fn put(&self, bytes: &[u8]) -> std::io::Result<String> {
        let digest = digest_of(bytes);
        let path = self.path_of(&digest).ok_or_else(|| std::io::Error::other("a computed digest is malformed"))?;
        if path.exists() {
            return Ok(digest);
        }
        let directory = path.parent().ok_or_else(|| std::io::Error::other("a blob path has no parent"))?;
        std::fs::create_dir_all(directory)?;
        let mut temporary = tempfile::NamedTempFile::new_in(self.root.join("tmp"))?;
        temporary.write_all(bytes)?;
        temporary.as_file().sync_all()?;
        temporary.persist(&path).map_err(|error| error.error)?;
        std::fs::File::open(directory)?.sync_all()?;
        Ok(digest)
    }

    /// The bytes of `digest`, if stored. A stored file whose bytes no longer hash to its name
    /// is reported as corrupt rather than served.
    pub fn get(&self, digest: &str) -> std::io::Result<Option<Vec<u8>>> {
        let Some(path) = self.path_of(digest) else { return Ok(None) };
        match std::fs::read(&path) {
            Ok(bytes) if digest_of(&bytes) == digest => Ok(Some(bytes)),
            Ok(_) => Err(std::io::Error::other(format!("blob {digest} is corrupt on disk"))),
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(error) => Err(error),
        }
    }

    /// `true` if `digest` is stored.
    pub fn contains(&self, digest: &str) -> bool {
        self.path_of(digest).is_some_and(|path| path.exists())
    }
}
